// SPDX-License-Identifier: MIT
// 16-bit FITS images through cfitsio.
//
// The image is stored the standard way for unsigned 16-bit data: BITPIX = 16
// with BZERO = 32768 and BSCALE = 1 (cfitsio's USHORT_IMG), so every reader
// (astropy, SExtractor, ds9) returns the same counts as the PNG. Row 0 of the
// cv::Mat is the first FITS row: FITS pixel (1, 1) is irtrack pixel
// (u, v) = (0, 0), i.e. x_fits = u + 1, y_fits = v + 1.
// cfitsio is not assumed to be thread-safe: call from one thread at a time.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <variant>
#include <vector>

namespace irtrack::render {

struct FitsCard {
  std::string key;  // at most 8 characters, upper case
  std::variant<std::string, double, long long, bool> value;
  std::string comment;
};

// Writes `pixels` with the header cards; overwrites `path`. Throws
// InputError naming the path and cfitsio's message on failure.
void WriteFitsU16(const std::filesystem::path& path, const cv::Mat1w& pixels,
                  const std::vector<FitsCard>& cards);

}  // namespace irtrack::render
