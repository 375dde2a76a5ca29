// SPDX-License-Identifier: MIT
// Frames from an HDF5 file: `irtrack render --format hdf5`'s
// `<camera_id>/frames.h5` (render/hdf5_writer.h, docs/datasets.md) or any
// file with a 3-D integer dataset /frames (frame, row, column) of values in
// 0..65535; /frame (the frame indices) and /t_s (mid-exposure times) are
// read when present, else the slices are frames 0, 1, ... Nothing else of
// the file is read (its /truth table is the scorer's, never the detector's).
//
// Threads: HDF5 calls are serialized by one lock; a chunk stored with the
// shuffle + deflate filters and one frame per chunk is read raw under the
// lock and decoded outside it, so several threads read in parallel.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace irtrack::detect {

struct Hdf5FrameList {
  int rows = 0, cols = 0;
  std::vector<long long> frame;             // index of each slice
  std::vector<std::optional<double>> t_s;   // [s] per slice when /t_s exists
};

// Throws InputError naming the file when it is not such a file.
Hdf5FrameList ListHdf5Frames(const std::filesystem::path& path);

// Slice `slot` (0-based) of /frames. Throws InputError naming the file.
cv::Mat1w ReadHdf5Frame(const std::filesystem::path& path, long long slot);

// Closes the files the readers keep open (each is opened once per process,
// on first use); the next read opens it afresh.
void CloseHdf5Frames();

// True for .h5, .hdf5, .he5.
bool IsHdf5Extension(const std::filesystem::path& path);

}  // namespace irtrack::detect
