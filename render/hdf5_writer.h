// SPDX-License-Identifier: MIT
// A camera's frames as one HDF5 file (`<camera_id>/frames.h5`, issue 24;
// layout in docs/datasets.md):
//   /frames     uint16 (frame, row, column), one chunk per frame, HDF5's
//               built-in shuffle + deflate filters (any HDF5 reader, h5py
//               included, decodes it with no plugin)
//   /frame      int64 (frame): the frame index of each slice
//   /t_s        float64 (frame): [s] mid-exposure time since the epoch
//   /truth      compound table, one row per slice, the columns of truth.csv
//   attributes  of the root: the camera (cameras.yaml's entry: id, pose,
//               intrinsics, size, timing), of the group /sensor: the sensor
//               block; numbers as float64 (arrays as arrays), text as strings
// The chunks are compressed by the threads that render (CompressFrameChunk:
// shuffle, then a Huffman-only zlib stream, render/deflate_huffman.h) and
// written here in order with H5Dwrite_chunk, so the file's bytes do not
// depend on the thread count. Only one thread uses an Hdf5FrameWriter.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace irtrack::render {

// The row of /truth (the truth.csv columns).
struct Hdf5TruthRow {
  long long frame = 0;
  double t_s = 0.0;
  double u_px = 0.0, v_px = 0.0;
  double centroid_u_px = 0.0, centroid_v_px = 0.0;
  double signal_e = 0.0, background_e = 0.0, peak_snr = 0.0;
  std::int8_t in_fov = 0, visible = 0;
  char phase[16] = {0};
};

// The filtered bytes of one frame's chunk (HDF5 shuffle, then deflate).
std::vector<std::uint8_t> CompressFrameChunk(const cv::Mat1w& pixels);

class Hdf5FrameWriter {
 public:
  // Creates `path` for `num_frames` frames of rows x cols; `camera` is the
  // camera's cameras.yaml entry (a map; its `sensor` map becomes /sensor).
  // Throws InputError naming the path when HDF5 fails.
  Hdf5FrameWriter(const std::filesystem::path& path, int rows, int cols, long long num_frames,
                  const YAML::Node& camera);
  ~Hdf5FrameWriter();
  Hdf5FrameWriter(const Hdf5FrameWriter&) = delete;
  Hdf5FrameWriter& operator=(const Hdf5FrameWriter&) = delete;

  // Slices are written in order 0, 1, ... num_frames - 1.
  void Write(long long frame, double t_s, const std::vector<std::uint8_t>& chunk, const Hdf5TruthRow& truth);
  // Writes /frame, /t_s and /truth and closes the file; throws if a slice is missing.
  void Close();

 private:
  void Check(long long status, const std::string& what) const;
  std::filesystem::path path_;
  long long num_frames_ = 0;
  long long written_ = 0;
  long long file_ = -1;     // hid_t
  long long frames_ = -1;   // hid_t of /frames
  std::vector<long long> frame_index_;
  std::vector<double> t_s_;
  std::vector<Hdf5TruthRow> truth_;
};

}  // namespace irtrack::render
