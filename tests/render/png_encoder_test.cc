// SPDX-License-Identifier: MIT
#include "render/png_encoder.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <random>

#include "core/error.h"

namespace irtrack::render {
namespace {

cv::Mat1w SensorLike(int rows, int cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 12.0);
  cv::Mat1w image(rows, cols);
  for (int v = 0; v < rows; ++v) {
    for (int u = 0; u < cols; ++u) {
      const double level = 900.0 + 3.0 * u + 2.0 * v + noise(rng);
      image(v, u) = static_cast<std::uint16_t>(std::clamp(level, 0.0, 65535.0));
    }
  }
  image(rows / 2, cols / 2) = 65535;  // a saturated pixel
  image(0, 0) = 0;
  return image;
}

TEST(EncodePng16, EveryLevelDecodesToTheSameCounts) {
  const cv::Mat1w image = SensorLike(37, 53, 1);
  for (int level = 0; level <= 9; ++level) {
    const std::vector<std::uint8_t> png = EncodePng16(image, level);
    const cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(decoded.type(), CV_16UC1) << "level " << level;
    EXPECT_EQ(cv::countNonZero(decoded != image), 0) << "level " << level;
  }
}

TEST(EncodePng16, TinyAndNonContinuousImages) {
  const cv::Mat1w one(1, 1, std::uint16_t{12345});
  EXPECT_EQ(cv::imdecode(EncodePng16(one, 1), cv::IMREAD_UNCHANGED).at<std::uint16_t>(0, 0), 12345);
  const cv::Mat1w big = SensorLike(40, 60, 2);
  const cv::Mat1w window = big(cv::Rect(5, 7, 31, 19));  // rows not contiguous
  const cv::Mat decoded = cv::imdecode(EncodePng16(window, 1), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cv::countNonZero(decoded != window), 0);
}

TEST(EncodePng16, Level1IsNearZlibsSizeAndSmallerThanStored) {
  const cv::Mat1w image = SensorLike(200, 300, 3);
  const double stored = static_cast<double>(EncodePng16(image, 0).size());
  const double huffman = static_cast<double>(EncodePng16(image, 1).size());
  const double zlib2 = static_cast<double>(EncodePng16(image, 2).size());
  EXPECT_LT(huffman, 0.6 * stored);
  EXPECT_LT(huffman, 1.05 * zlib2);
}

TEST(EncodePng16, BadInputIsRefused) {
  EXPECT_THROW(EncodePng16(cv::Mat1w(4, 4, std::uint16_t{0}), 10), ConfigError);
  EXPECT_THROW(EncodePng16(cv::Mat1w(4, 4, std::uint16_t{0}), -1), ConfigError);
  EXPECT_THROW(EncodePng16(cv::Mat1w(), 1), ConfigError);
}

}  // namespace
}  // namespace irtrack::render
