// SPDX-License-Identifier: MIT
// 16-bit FITS images through cfitsio.
//
// The image is stored the standard way for unsigned 16-bit data: BITPIX = 16
// with BZERO = 32768 and BSCALE = 1 (cfitsio's USHORT_IMG), so every reader
// (astropy, SExtractor, ds9) returns the same counts as the PNG. Row 0 of the
// cv::Mat is the first FITS row: FITS pixel (1, 1) is irtrack pixel
// (u, v) = (0, 0), i.e. x_fits = u + 1, y_fits = v + 1.
// Compressed (issue 24): cfitsio's tile compression, one tile per row, the
// way fpack stores integer images: an empty primary HDU and the image in a
// BINTABLE extension (ZIMAGE = T) that astropy opens as a CompImageHDU and
// cfitsio-based readers (ds9, SExtractor, irtrack detect) read as an image.
// Both lossless on integers: Rice is the usual choice and fast; gzip (GZIP_2,
// byte-shuffled) is ~20x slower here and a few % larger (docs/datasets.md).
// cfitsio is built reentrant on Debian (fits_is_reentrant()): different
// files may be written from different threads at once; WriteFitsU16 checks
// and serializes the calls when it is not.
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

enum class FitsCompression { kNone, kRice, kGzip };
// "none", "rice", "gzip"; anything else a ConfigError naming the option.
FitsCompression ParseFitsCompression(const std::string& name);
const char* FitsCompressionName(FitsCompression compression);

// Writes `pixels` with the header cards; overwrites `path`. Throws
// InputError naming the path and cfitsio's message on failure.
void WriteFitsU16(const std::filesystem::path& path, const cv::Mat1w& pixels,
                  const std::vector<FitsCard>& cards,
                  FitsCompression compression = FitsCompression::kNone);

}  // namespace irtrack::render
