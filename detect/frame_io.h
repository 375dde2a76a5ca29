// SPDX-License-Identifier: MIT
// Reading and writing single frames: 16-bit grayscale PNG and FITS.
//
// PNG: read with cv::imread(IMREAD_UNCHANGED); anything but one channel of
// 16-bit depth (8-bit, colour, 16-bit colour) is an InputError naming the
// file, as is a file OpenCV cannot decode (corrupt or truncated).
// FITS (cfitsio): the primary HDU must be a 2-D image of BITPIX 16 (with
// BZERO 32768, i.e. unsigned 16-bit) or BITPIX 32 with values in 0..65535;
// the header key T_S (mid-exposure time [s]) is returned when present. A
// tile-compressed file (fpack's layout: an empty primary HDU, the image in
// the first extension) is read the same way.
// HDF5: a camera's frames in one file (detect/hdf5_frames.h).
// Pixel (x, y) of the array is u = x, v = y in both formats (FITS's first
// row is stored first; no flip), the pixel convention of docs/design.md.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace irtrack::detect {

// The largest frame the readers accept: 32768 px a side and 2^27 pixels
// (256 MB of 16-bit counts); a header that claims more is an InputError
// before anything is allocated (issue 21: a corrupt header must not become
// a multi-gigabyte allocation).
constexpr long long kMaxFrameSide = 32768;
constexpr long long kMaxFramePixels = 1LL << 27;
// Throws InputError naming `path` when width x height is outside the limits.
void CheckFrameSize(const std::filesystem::path& path, long long width, long long height);

struct LoadedFrame {
  cv::Mat1w image;
  std::optional<double> t_s;  // [s] from a FITS header's T_S
};

// Throws InputError naming the file on any problem.
cv::Mat1w ReadPng16(const std::filesystem::path& path);
LoadedFrame ReadFits(const std::filesystem::path& path);
// By extension (.png, .fits, .fit, .fts).
LoadedFrame ReadFrame(const std::filesystem::path& path);

// Writes a 16-bit FITS image (BITPIX 16, BZERO 32768) with optional header
// keys T_S, CAMERA and FRAME. Overwrites. Throws InputError on failure.
void WriteFits16(const std::filesystem::path& path, const cv::Mat1w& image,
                 std::optional<double> t_s = std::nullopt, const std::string& camera_id = "",
                 std::optional<long long> frame_index = std::nullopt);

// One frame of a sequence: a file, or a slice of an HDF5 file.
struct FrameFile {
  long long index = 0;
  std::filesystem::path path;
  long long slot = -1;            // >= 0: the slice of the HDF5 file `path`
  std::optional<double> t_s;      // [s] the HDF5 file's /t_s of the slice
};

// A frame of either kind (InputError naming the file).
LoadedFrame ReadFrame(const FrameFile& frame);

// Which files of a directory make the sequence.
enum class FrameFormat { kAuto, kPng, kFits, kHdf5 };
FrameFormat ParseFrameFormat(const std::string& name);  // "auto", "png", "fits", "hdf5"

// The frames of `dir`: files named <integer>.png / .fits (any zero padding),
// sorted by index. With kAuto, FITS is preferred where both exist (it is
// faster to read and carries T_S). HDF5: `dir` itself an .h5 file, or
// `dir`.h5 beside it (a dataset's <camera>/frames.h5 for <camera>/frames)
// with kHdf5, or with kAuto when the directory does not exist. Throws
// InputError if there is no such directory or file or it holds no frame; a
// name that is not an integer is ignored.
std::vector<FrameFile> ListFrames(const std::filesystem::path& dir, FrameFormat format);

// Indices missing from a sequence: its step is the smallest difference
// between consecutive indices (1 normally, N for a dataset rendered
// "--every N"), and every index on that grid between the first and the last
// that has no file is missing.
std::vector<long long> MissingFrames(const std::vector<FrameFile>& frames);

}  // namespace irtrack::detect
