// SPDX-License-Identifier: MIT
// Writes small frames of every format the detector reads (PNG at levels 0
// and 1, FITS plain / Rice / gzip, HDF5) into DIR: the frame readers' seed
// corpus (fuzz/CMakeLists.txt).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <yaml-cpp/yaml.h>

#include "render/fits_writer.h"
#include "render/hdf5_writer.h"
#include "render/png_encoder.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_frame_seeds DIR\n";
    return 2;
  }
  namespace fs = std::filesystem;
  using namespace irtrack::render;
  const fs::path dir = argv[1];
  fs::create_directories(dir);
  cv::Mat1w image(12, 16);
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) image(v, u) = static_cast<std::uint16_t>(500 + 37 * u + 11 * v + (u * v) % 7);
  }
  image(6, 8) = 16000;
  for (int level : {0, 1}) {
    const std::vector<std::uint8_t> png = EncodePng16(image, level);
    std::ofstream(dir / ("level" + std::to_string(level) + ".png"), std::ios::binary)
        .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  }
  WriteFitsU16(dir / "plain.fits", image, {{"T_S", 1.25, "time"}});
  WriteFitsU16(dir / "rice.fits", image, {{"T_S", 1.25, "time"}}, FitsCompression::kRice);
  WriteFitsU16(dir / "gzip.fits", image, {{"T_S", 1.25, "time"}}, FitsCompression::kGzip);
  YAML::Node camera;
  camera["id"] = "sat1";
  Hdf5FrameWriter h5(dir / "frames.h5", image.rows, image.cols, 2, camera);
  h5.Write(7, 0.7, CompressFrameChunk(image), Hdf5TruthRow{});
  h5.Write(8, 0.8, CompressFrameChunk(image), Hdf5TruthRow{});
  h5.Close();
  return 0;
}
