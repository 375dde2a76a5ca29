// SPDX-License-Identifier: MIT
// libFuzzer target: the readers of a dataset's and a run's files:
// detections.csv, tracks.csv, burnout.yaml, cameras.yaml, camera.yaml, any
// CSV table.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/csv.h"
#include "detect/dataset_io.h"
#include "fuzz/fuzz_util.h"

// Each reader gets the whole input (the seeds are real files of each kind).
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace irtrack;
  using fuzz::Refused;
  Refused([&] { detect::ReadDetectionsCsv(fuzz::WriteInput("detections.csv", data, size), "sat1"); });
  Refused([&] { detect::ReadTracksCsv(fuzz::WriteInput("tracks.csv", data, size), "sat1"); });
  Refused([&] { detect::ReadBurnoutYaml(fuzz::WriteInput("burnout.yaml", data, size)); });
  Refused([&] { detect::LoadCameras(fuzz::WriteInput("cameras.yaml", data, size)); });
  Refused([&] { detect::LoadCameraYaml(fuzz::WriteInput("camera.yaml", data, size)); });
  Refused([&] { CsvTable::Parse(std::string(reinterpret_cast<const char*>(data), size), "fuzz.csv"); });
  return 0;
}
