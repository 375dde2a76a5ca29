// SPDX-License-Identifier: MIT
#include "render/fits_writer.h"

#include <fitsio.h>
#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
#include "tests/testutil/testutil.h"

namespace irtrack::render {
namespace {

TEST(WriteFitsU16, StoresUint16WithBzeroAndExactHeaderValues) {
  testutil::TempDir tmp;
  cv::Mat1w image(3, 5);
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 5; ++x) image(y, x) = static_cast<std::uint16_t>(y * 20000 + x * 7);
  }
  image(2, 4) = 65535;
  const double t_s = 123.456789012345678;
  const std::filesystem::path path = tmp.path() / "f.fits";
  WriteFitsU16(path, image,
               {{"T_S", t_s, "time"}, {"CAMERA", std::string("sat1"), "id"},
                {"FRAME", 42LL, "frame"}, {"FLAG", true, "a flag"}});
  // Overwrites.
  WriteFitsU16(path, image,
               {{"T_S", t_s, "time"}, {"CAMERA", std::string("sat1"), "id"},
                {"FRAME", 42LL, "frame"}, {"FLAG", true, "a flag"}});

  int status = 0;
  fitsfile* f = nullptr;
  ASSERT_EQ(fits_open_file(&f, path.c_str(), READONLY, &status), 0);
  int bitpix = 0, naxis = 0;
  long naxes[2] = {0, 0};
  fits_get_img_param(f, 2, &bitpix, &naxis, naxes, &status);
  EXPECT_EQ(bitpix, 16);
  EXPECT_EQ(naxes[0], 5);  // NAXIS1 = columns
  EXPECT_EQ(naxes[1], 3);
  double bzero = 0.0, read_t = 0.0;
  long long frame = 0;
  int flag = 0;
  char camera[FLEN_VALUE] = {0};
  fits_read_key(f, TDOUBLE, "BZERO", &bzero, nullptr, &status);
  fits_read_key(f, TDOUBLE, "T_S", &read_t, nullptr, &status);
  fits_read_key(f, TLONGLONG, "FRAME", &frame, nullptr, &status);
  fits_read_key(f, TLOGICAL, "FLAG", &flag, nullptr, &status);
  fits_read_key(f, TSTRING, "CAMERA", camera, nullptr, &status);
  EXPECT_EQ(bzero, 32768.0);
  EXPECT_EQ(read_t, t_s);  // 17 significant digits round-trip
  EXPECT_EQ(frame, 42);
  EXPECT_EQ(flag, 1);
  EXPECT_STREQ(camera, "sat1");
  cv::Mat1w back(3, 5);
  int any_null = 0;
  fits_read_img(f, TUSHORT, 1, 15, nullptr, back.ptr<std::uint16_t>(), &any_null, &status);
  fits_close_file(f, &status);
  ASSERT_EQ(status, 0);
  EXPECT_EQ(cv::countNonZero(back != image), 0);  // first FITS row = image row 0
}

TEST(WriteFitsU16, UnwritablePathIsAnInputError) {
  try {
    WriteFitsU16("/nonexistent_dir_irtrack/f.fits", cv::Mat1w(2, 2, std::uint16_t{1}), {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_irtrack/f.fits: cannot write FITS"), std::string::npos);
  }
}


// An image with every kind of Rice block: noise (split blocks), flat runs
// (all-equal blocks), jumps of the whole 16-bit range (raw blocks), the
// extremes, and a row length that leaves a short last block.
cv::Mat1w RiceTestImage() {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 30.0);
  cv::Mat1w image(9, 75);
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      double value = 2000.0 + 10.0 * u + noise(rng);
      if (v == 2) value = 777.0;                                   // flat row
      if (v == 3) value = (u % 2 == 0) ? 0.0 : 65535.0;            // full-range jumps
      if (v == 4) value = static_cast<double>(rng() % 65536);      // white noise
      image(v, u) = static_cast<std::uint16_t>(std::clamp(value, 0.0, 65535.0));
    }
  }
  return image;
}

cv::Mat1w ReadImage(const std::filesystem::path& path) {
  int status = 0;
  fitsfile* f = nullptr;
  fits_open_image(&f, path.c_str(), READONLY, &status);
  int bitpix = 0, naxis = 0;
  long naxes[2] = {0, 0};
  fits_get_img_param(f, 2, &bitpix, &naxis, naxes, &status);
  cv::Mat1w image(static_cast<int>(naxes[1]), static_cast<int>(naxes[0]));
  int any_null = 0;
  fits_read_img(f, TUSHORT, 1, static_cast<LONGLONG>(image.total()), nullptr, image.ptr<std::uint16_t>(), &any_null,
                &status);
  fits_close_file(f, &status);
  EXPECT_EQ(status, 0) << path;
  return image;
}

// The tiles' bytes (the heap) of a compressed file, row by row.
std::vector<std::vector<std::uint8_t>> Tiles(const std::filesystem::path& path) {
  int status = 0;
  fitsfile* f = nullptr;
  fits_open_diskfile(&f, path.c_str(), READONLY, &status);
  int type = 0;
  fits_movabs_hdu(f, 2, &type, &status);
  long rows = 0;
  fits_get_num_rows(f, &rows, &status);
  std::vector<std::vector<std::uint8_t>> tiles;
  for (long r = 1; r <= rows; ++r) {
    LONGLONG length = 0, offset = 0;
    fits_read_descriptll(f, 1, r, &length, &offset, &status);
    std::vector<std::uint8_t> bytes(static_cast<size_t>(length));
    int any_null = 0;
    fits_read_col(f, TBYTE, 1, r, 1, length, nullptr, bytes.data(), &any_null, &status);
    tiles.push_back(bytes);
  }
  fits_close_file(f, &status);
  EXPECT_EQ(status, 0) << path;
  return tiles;
}

TEST(WriteFitsU16, RiceIsLosslessAndCfitsiosOwnCode) {
  testutil::TempDir tmp;
  const cv::Mat1w image = RiceTestImage();
  const std::filesystem::path ours = tmp.path() / "ours.fits";
  WriteFitsU16(ours, image, {{"T_S", 1.5, "time"}}, FitsCompression::kRice);
  EXPECT_EQ(cv::countNonZero(ReadImage(ours) != image), 0);
  // cfitsio compressing the same image itself.
  const std::filesystem::path theirs = tmp.path() / "theirs.fits";
  int status = 0;
  fitsfile* f = nullptr;
  fits_create_file(&f, theirs.c_str(), &status);
  fits_set_compression_type(f, RICE_1, &status);
  long naxes[2] = {image.cols, image.rows};
  fits_create_img(f, USHORT_IMG, 2, naxes, &status);
  fits_write_img(f, TUSHORT, 1, static_cast<LONGLONG>(image.total()),
                 const_cast<std::uint16_t*>(image.ptr<std::uint16_t>()), &status);
  fits_close_file(f, &status);
  ASSERT_EQ(status, 0);
  EXPECT_EQ(Tiles(ours), Tiles(theirs));
  double t = 0.0;
  fits_open_image(&f, ours.c_str(), READONLY, &status);
  fits_read_key(f, TDOUBLE, "T_S", &t, nullptr, &status);
  fits_close_file(f, &status);
  EXPECT_EQ(t, 1.5);
}

TEST(WriteFitsU16, GzipIsLossless) {
  testutil::TempDir tmp;
  const cv::Mat1w image = RiceTestImage();
  WriteFitsU16(tmp.path() / "g.fits", image, {}, FitsCompression::kGzip);
  EXPECT_EQ(cv::countNonZero(ReadImage(tmp.path() / "g.fits") != image), 0);
}

}  // namespace
}  // namespace irtrack::render
