// SPDX-License-Identifier: MIT
// 16-bit greyscale PNG in memory, encoded by the thread that rendered the
// frame (render/dataset_writer.cc writes the bytes in order).
//
// Every row is filtered with PNG's Sub filter (the difference to the pixel
// on the left, byte by byte: the high bytes of a smooth background become
// zeros) and the image is one zlib stream in one IDAT chunk:
//   level 0      stored blocks (no compression);
//   level 1      Huffman-only blocks (render/deflate_huffman.h), the default:
//                within 1 % of zlib's level-1 size on rendered frames, ~6x faster;
//   levels 2-9   zlib's deflate at that level (LZ77 + Huffman): at most 8 % smaller
//                at 4-160x the time (docs/datasets.md has the measured trade).
// Readers: any PNG decoder (libpng, OpenCV, PIL, astropy's imageio users).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace irtrack::render {

constexpr int kDefaultPngCompression = 1;

// Throws ConfigError for a level outside 0-9, RuntimeFailure if zlib fails.
std::vector<std::uint8_t> EncodePng16(const cv::Mat1w& pixels, int level);
// The same into `png` (cleared first; its capacity is reused, so a thread
// that keeps one vector does not fault in fresh pages every frame).
void EncodePng16(const cv::Mat1w& pixels, int level, std::vector<std::uint8_t>* png);

}  // namespace irtrack::render
