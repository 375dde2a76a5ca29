// SPDX-License-Identifier: MIT
#include "detect/frame_io.h"

#include <fitsio.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fstream>

#include "core/error.h"
#include "tests/testutil/testutil.h"

namespace irtrack::detect {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

cv::Mat1w Ramp(int w, int h) {
  cv::Mat1w m(h, w);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m(y, x) = static_cast<std::uint16_t>(1000 + 37 * x + 1001 * y);
  return m;
}

// The message names the file and says what is wrong.
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

void Truncate(const fs::path& path, double fraction) {
  const auto size = fs::file_size(path);
  fs::resize_file(path, static_cast<std::uintmax_t>(size * fraction));
}

TEST(ReadPng16, RoundTripAndPixelConvention) {
  testutil::TempDir dir;
  const cv::Mat1w image = Ramp(7, 5);
  const fs::path path = dir.path() / "000003.png";
  cv::imwrite(path.string(), image);
  const cv::Mat1w read = ReadPng16(path);
  ASSERT_EQ(read.size(), image.size());
  EXPECT_EQ(cv::norm(read, image, cv::NORM_INF), 0.0);
  EXPECT_EQ(read(2, 4), 1000 + 37 * 4 + 1001 * 2);  // (v = 2, u = 4)
}

TEST(ReadPng16, BadImagesAreClearErrors) {
  testutil::TempDir dir;
  const fs::path corrupt = dir.path() / "corrupt.png";
  std::ofstream(corrupt) << "\x89PNG\r\n\x1a\n this is not a png at all";
  EXPECT_THAT(ErrorOf([&] { ReadPng16(corrupt); }),
              ::testing::AllOf(HasSubstr("corrupt.png"), HasSubstr("cannot decode")));

  const fs::path truncated = dir.path() / "truncated.png";
  cv::Mat1w big(200, 300);
  cv::randu(big, 0, 65535);
  cv::imwrite(truncated.string(), big);
  Truncate(truncated, 0.5);
  EXPECT_THAT(ErrorOf([&] { ReadPng16(truncated); }), HasSubstr("truncated.png"));

  const fs::path eight = dir.path() / "eight.png";
  cv::imwrite(eight.string(), cv::Mat1b(10, 10, uchar(7)));
  EXPECT_THAT(ErrorOf([&] { ReadPng16(eight); }),
              ::testing::AllOf(HasSubstr("eight.png"), HasSubstr("8-bit")));

  const fs::path colour = dir.path() / "colour.png";
  cv::imwrite(colour.string(), cv::Mat3w(10, 10, cv::Vec3w(1, 2, 3)));
  EXPECT_THAT(ErrorOf([&] { ReadPng16(colour); }),
              ::testing::AllOf(HasSubstr("colour.png"), HasSubstr("3 channels")));

  EXPECT_THAT(ErrorOf([&] { ReadPng16(dir.path() / "absent.png"); }), HasSubstr("no such file"));
}

TEST(ReadFits, RoundTripWithTime) {
  testutil::TempDir dir;
  const cv::Mat1w image = Ramp(9, 6);
  const fs::path path = dir.path() / "000012.fits";
  WriteFits16(path, image, 123.456, "sat1", 12);
  const LoadedFrame f = ReadFits(path);
  EXPECT_EQ(cv::norm(f.image, image, cv::NORM_INF), 0.0);
  ASSERT_TRUE(f.t_s.has_value());
  EXPECT_DOUBLE_EQ(*f.t_s, 123.456);
  EXPECT_EQ(ReadFrame(path).image(3, 5), image(3, 5));
}

TEST(ReadFits, BadFilesAreClearErrors) {
  testutil::TempDir dir;
  const fs::path truncated = dir.path() / "truncated.fits";
  WriteFits16(truncated, Ramp(300, 200));
  Truncate(truncated, 0.5);
  EXPECT_THAT(ErrorOf([&] { ReadFits(truncated); }), HasSubstr("truncated.fits"));

  const fs::path garbage = dir.path() / "garbage.fits";
  std::ofstream(garbage) << "SIMPLE  = nonsense";
  EXPECT_THAT(ErrorOf([&] { ReadFits(garbage); }), HasSubstr("garbage.fits"));

  // A float image is not a frame of counts.
  const fs::path floats = dir.path() / "float.fits";
  {
    fitsfile* f = nullptr;
    int status = 0;
    fits_create_diskfile(&f, floats.c_str(), &status);
    long naxes[2] = {4, 4};
    fits_create_img(f, FLOAT_IMG, 2, naxes, &status);
    float data[16] = {};
    long first[2] = {1, 1};
    fits_write_pix(f, TFLOAT, first, 16, data, &status);
    fits_close_file(f, &status);
    ASSERT_EQ(status, 0);
  }
  EXPECT_THAT(ErrorOf([&] { ReadFits(floats); }),
              ::testing::AllOf(HasSubstr("float.fits"), HasSubstr("BITPIX = -32")));
  EXPECT_THAT(ErrorOf([&] { ReadFrame(dir.path() / "frame.tif"); }), HasSubstr("unknown frame format"));
}

// Found by fuzz/frame_readers: a Rice-compressed image with BYTEPIX = 3
// crashed cfitsio 4.2's decoder (SEGV in fits_rdecomp); the keys the
// decoders trust are checked first.
TEST(ReadFits, CompressionKeysOutsideTheConventionAreRefusedBeforeDecoding) {
  const std::string path = testutil::SourcePath("tests/data/detect/fuzz/rice_bytepix3.fits");
  EXPECT_THAT(ErrorOf([&] { ReadFits(path); }),
              HasSubstr("rice_bytepix3.fits: compressed image: BYTEPIX = 3 is not allowed by the tiled-image convention"));
}

TEST(CheckFrameSize, AHeaderClaimingAHugeFrameIsRefusedBeforeAllocation) {
  EXPECT_NO_THROW(CheckFrameSize("f.fits", 1280, 960));
  EXPECT_THAT(ErrorOf([] { CheckFrameSize("f.fits", 65536, 2); }),
              HasSubstr("f.fits: frame of 65536 x 2 px is outside the readers' limits"));
  EXPECT_THAT(ErrorOf([] { CheckFrameSize("f.fits", 20000, 20000); }), HasSubstr("outside the readers' limits"));
  EXPECT_THAT(ErrorOf([] { CheckFrameSize("f.fits", 0, 10); }), HasSubstr("outside the readers' limits"));
}

TEST(ListFrames, ParsesAnyPaddingAndFindsGaps) {
  testutil::TempDir dir;
  const cv::Mat1w image = Ramp(4, 4);
  for (const char* name : {"0.png", "00001.png", "000002.png", "5.png", "notes.txt", "x7.png"}) {
    std::ofstream(dir.path() / name) << "";
  }
  WriteFits16(dir.path() / "2.fits", image);
  const auto all = ListFrames(dir.path(), FrameFormat::kAuto);
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(all[2].index, 2);
  EXPECT_EQ(all[2].path.extension(), ".fits");  // FITS preferred
  EXPECT_EQ(all[3].index, 5);
  EXPECT_EQ(ListFrames(dir.path(), FrameFormat::kPng)[2].path.extension(), ".png");
  EXPECT_EQ(MissingFrames(all), (std::vector<long long>{3, 4}));
  // A sequence rendered every 5th frame has no gaps.
  std::vector<FrameFile> every5 = {{0, ""}, {5, ""}, {10, ""}, {20, ""}};
  EXPECT_EQ(MissingFrames(every5), (std::vector<long long>{15}));
  EXPECT_THROW(ListFrames(dir.path() / "nope", FrameFormat::kAuto), InputError);
  testutil::TempDir empty;
  EXPECT_THROW(ListFrames(empty.path(), FrameFormat::kAuto), InputError);
  EXPECT_THROW(ParseFrameFormat("jpeg"), ConfigError);
}

}  // namespace
}  // namespace irtrack::detect
