// SPDX-License-Identifier: MIT
#include "render/fits_writer.h"

#include <fitsio.h>
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace irtrack::render
