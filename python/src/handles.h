// SPDX-License-Identifier: MIT
// The C++ objects behind irtrack's Python classes, shared by the binding
// files (python/src/bind_*.cc).
#pragma once

#include <pybind11/pybind11.h>

#include <opencv2/core.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "apps/scenario_file.h"
#include "detect/dataset_io.h"
#include "render/frame_renderer.h"
#include "sim/flight.h"
#include "sim/satellite_camera.h"

namespace irtrack::python {

namespace py = pybind11;

// A parsed scenario file; the flight, the cameras and the renderer are made
// on first use (each once, with the GIL released) and then shared.
class ScenarioHandle {
 public:
  ScenarioHandle(apps::ScenarioFile file, std::string source)
      : file_(std::move(file)), source_(std::move(source)) {}

  const apps::ScenarioFile& file() const { return file_; }
  const std::string& source() const { return source_; }
  // Called with the GIL held; they release it while they compute.
  const sim::TruthTrajectory& Truth();
  const std::vector<sim::SatelliteCamera>& Cameras();
  // ValueError when the scenario has no render: section.
  const render::FrameRenderer& Renderer();
  // Index of a camera id; KeyError naming the ids when there is none.
  size_t CameraIndex(const std::string& id);

 private:
  apps::ScenarioFile file_;
  std::string source_;
  std::mutex mutex_;
  std::unique_ptr<sim::TruthTrajectory> truth_;
  std::unique_ptr<std::vector<sim::SatelliteCamera>> cameras_;
  std::unique_ptr<render::FrameRenderer> renderer_;
};

// A camera as the detector knows it (detect::CameraDescription) and, when
// it comes from a scenario or a cameras.yaml, its pose and intrinsics.
struct CameraHandle {
  detect::CameraDescription description;
  std::optional<sim::SatelliteCamera> pose;
  py::object sensor = py::none();  // the renderer's sensor block as a dict, when known

  // The limb exclusion mask for `margin_px` (empty without a pose), made
  // once per margin. Called with the GIL held.
  std::shared_ptr<const cv::Mat1b> LimbMask(int margin_px);

 private:
  std::mutex mutex_;
  std::map<int, std::shared_ptr<const cv::Mat1b>> masks_;
};

// The camera of a scenario (pose, intrinsics and, with a render: section,
// the sensor block), parsed as irtrack detect parses cameras.yaml.
std::shared_ptr<CameraHandle> CameraFromScenario(ScenarioHandle& scenario, size_t index);
// From a cameras.yaml entry's reader (pose kept when the entry has one).
std::shared_ptr<CameraHandle> CameraFromDescription(const detect::CameraDescription& description,
                                                   const std::optional<sim::SatelliteCamera>& pose,
                                                   py::object sensor);

void BindScenario(py::module_& m);
void BindDetect(py::module_& m);
void BindEstimate(py::module_& m);

}  // namespace irtrack::python
