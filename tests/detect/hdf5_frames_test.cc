// SPDX-License-Identifier: MIT
#include "detect/hdf5_frames.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include <fstream>
#include <functional>

#include "core/error.h"
#include "detect/frame_io.h"
#include "tests/testutil/testutil.h"

namespace irtrack::detect {
namespace {

namespace fs = std::filesystem;

// A file another tool might write: /frames int32 (contiguous, no filters),
// optionally /frame and /t_s.
void WritePlainFile(const fs::path& path, const std::vector<std::int32_t>& values, hsize_t frames, hsize_t rows,
                    hsize_t cols, bool with_index) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dims[3] = {frames, rows, cols};
  const hid_t space = H5Screate_simple(3, dims, nullptr);
  const hid_t set = H5Dcreate2(file, "frames", H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(set, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  H5Dclose(set);
  H5Sclose(space);
  if (with_index) {
    const std::vector<long long> index = {10, 20};
    const std::vector<double> t = {1.0, 2.0};
    const hsize_t n = 2;
    const hid_t s1 = H5Screate_simple(1, &n, nullptr);
    const hid_t d1 = H5Dcreate2(file, "frame", H5T_STD_I64LE, s1, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d1, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, index.data());
    const hid_t d2 = H5Dcreate2(file, "t_s", H5T_IEEE_F64LE, s1, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d2, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data());
    H5Dclose(d1);
    H5Dclose(d2);
    H5Sclose(s1);
  }
  H5Fclose(file);
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no InputError";
}

TEST(Hdf5Frames, ReadsAnotherToolsPlainFileAndItsIndex) {
  testutil::TempDir tmp;
  std::vector<std::int32_t> values(2 * 3 * 4);
  for (size_t i = 0; i < values.size(); ++i) values[i] = static_cast<std::int32_t>(1000 * i);
  WritePlainFile(tmp.path() / "cam.h5", values, 2, 3, 4, true);
  const std::vector<FrameFile> frames = ListFrames(tmp.path() / "cam.h5", FrameFormat::kAuto);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].index, 20);
  ASSERT_TRUE(frames[1].t_s.has_value());
  EXPECT_EQ(*frames[1].t_s, 2.0);
  const LoadedFrame second = ReadFrame(frames[1]);
  ASSERT_EQ(second.image.rows, 3);
  ASSERT_EQ(second.image.cols, 4);
  EXPECT_EQ(second.image(2, 3), 1000 * 23);  // frames[1, v=2, u=3]
  EXPECT_EQ(second.image(0, 0), 1000 * 12);
}

TEST(Hdf5Frames, ADatasetsFramesH5IsFoundBesideTheFramesDirectory) {
  testutil::TempDir tmp;
  fs::create_directories(tmp.path() / "sat1");
  WritePlainFile(tmp.path() / "sat1" / "frames.h5", std::vector<std::int32_t>(2 * 2 * 2, 7), 2, 2, 2, false);
  const std::vector<FrameFile> frames = ListFrames(tmp.path() / "sat1" / "frames", FrameFormat::kAuto);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].index, 0);  // no /frame: slices are frames 0, 1, ...
  EXPECT_FALSE(frames[0].t_s.has_value());
  EXPECT_EQ(ReadFrame(frames[1]).image(1, 1), 7);
  EXPECT_THAT(ErrorOf([&] { ListFrames(tmp.path() / "sat1" / "frames", FrameFormat::kPng); }),
              ::testing::HasSubstr("frame directory does not exist"));
  EXPECT_THAT(ErrorOf([&] { ListFrames(tmp.path() / "none" / "frames", FrameFormat::kHdf5); }),
              ::testing::HasSubstr("no HDF5 frames"));
}

TEST(Hdf5Frames, BadFilesAreInputErrorsNamingTheFile) {
  testutil::TempDir tmp;
  std::ofstream(tmp.path() / "text.h5") << "not hdf5";
  EXPECT_THAT(ErrorOf([&] { ListHdf5Frames(tmp.path() / "text.h5"); }),
              ::testing::AllOf(::testing::HasSubstr("text.h5"), ::testing::HasSubstr("not an HDF5 file")));
  std::vector<std::int32_t> values(1 * 2 * 2, 5);
  values[3] = 70000;
  WritePlainFile(tmp.path() / "wide.h5", values, 1, 2, 2, false);
  EXPECT_THAT(ErrorOf([&] { ReadHdf5Frame(tmp.path() / "wide.h5", 0); }),
              ::testing::HasSubstr("pixel value 70000 is outside 0..65535"));
  EXPECT_THAT(ErrorOf([&] { ReadHdf5Frame(tmp.path() / "wide.h5", 1); }),
              ::testing::HasSubstr("frame slot 1 is outside the 1 slices"));
  const hid_t file = H5Fcreate((tmp.path() / "empty.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Fclose(file);
  EXPECT_THAT(ErrorOf([&] { ListHdf5Frames(tmp.path() / "empty.h5"); }), ::testing::HasSubstr("no dataset /frames"));
  EXPECT_THAT(ErrorOf([&] { ListHdf5Frames(tmp.path() / "missing.h5"); }), ::testing::HasSubstr("no such file"));
}

}  // namespace
}  // namespace irtrack::detect
