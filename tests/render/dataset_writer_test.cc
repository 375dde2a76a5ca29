// SPDX-License-Identifier: MIT
#include "render/dataset_writer.h"
#include "render/hdf5_writer.h"

#include <fitsio.h>
#include <hdf5.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "core/csv.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "detect/frame_io.h"
#include "detect/hdf5_frames.h"
#include "sim/truth_io.h"
#include "tests/render/render_testing.h"
#include "tests/testutil/testutil.h"

namespace irtrack::render {
namespace {

namespace fs = std::filesystem;
using rendertest::Paper;

// Two small cameras around the midcourse target, so a dataset takes
// milliseconds.
struct SmallDataset {
  std::vector<sim::SatelliteCamera> cameras;
  std::unique_ptr<FrameRenderer> renderer;
  long long first = 0;
};

SmallDataset MakeSmall() {
  const rendertest::Reference& ref = Paper();
  SmallDataset s;
  s.first = rendertest::MidcourseFrame(ref);
  s.cameras = {rendertest::WindowAround(ref, 0, s.first, 80, 64, 0.25, 0.5),
               rendertest::WindowAround(ref, 1, s.first, 80, 64, 0.75, 0.1)};
  s.cameras[0].id = "sat1";
  s.cameras[1].id = "sat2";
  s.renderer = std::make_unique<FrameRenderer>(ref.config, ref.scenario, ref.truth, s.cameras);
  return s;
}

cv::Mat1w ReadFits(const fs::path& path, std::map<std::string, double>* keys) {
  int status = 0;
  fitsfile* f = nullptr;
  EXPECT_EQ(fits_open_file(&f, path.c_str(), READONLY, &status), 0) << path;
  int bitpix = 0, naxis = 0;
  long naxes[2] = {0, 0};
  fits_get_img_param(f, 2, &bitpix, &naxis, naxes, &status);
  EXPECT_EQ(bitpix, 16);
  EXPECT_EQ(naxis, 2);
  for (const char* key : {"BZERO", "T_S", "FRAME", "EXPTIME", "PSFSIG", "GAIN", "SAT_X", "CFE11", "FX", "CY"}) {
    double v = 0.0;
    int s = 0;
    fits_read_key(f, TDOUBLE, key, &v, nullptr, &s);
    EXPECT_EQ(s, 0) << key;
    (*keys)[key] = v;
  }
  char camera[FLEN_VALUE] = {0};
  fits_read_key(f, TSTRING, "CAMERA", camera, nullptr, &status);
  (*keys)["CAMERA_IS_SAT1"] = std::string(camera) == "sat1" ? 1.0 : 0.0;
  cv::Mat1w pixels(static_cast<int>(naxes[1]), static_cast<int>(naxes[0]));
  int any_null = 0;
  fits_read_img(f, TUSHORT, 1, static_cast<LONGLONG>(pixels.total()), nullptr, pixels.ptr<std::uint16_t>(),
                &any_null, &status);
  fits_close_file(f, &status);
  EXPECT_EQ(status, 0);
  return pixels;
}

TEST(WriteDataset, WritesTheLayoutAndPngEqualsFits) {
  const SmallDataset s = MakeSmall();
  testutil::TempDir tmp;
  DatasetOptions options;
  options.out_dir = tmp.path() / "ds";
  options.write_fits = true;
  options.first_frame = s.first;
  options.end_frame = s.first + 4;
  options.every = 2;
  const DatasetSummary summary = WriteDataset(*s.renderer, options);
  ASSERT_EQ(summary.cameras.size(), 2u);
  EXPECT_EQ(summary.cameras[0].frames_written, 2);
  for (const char* file : {"manifest.yaml", "cameras.yaml", "scenario.yaml", "truth/trajectory.csv",
                           "truth/events.yaml", "sat1/track.csv", "sat1/truth.csv", "sat2/truth.csv"}) {
    EXPECT_TRUE(fs::exists(options.out_dir / file)) << file;
  }
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld", s.first + 2);
  const fs::path png = options.out_dir / "sat1" / "frames" / (std::string(name) + ".png");
  const fs::path fits = options.out_dir / "sat1" / "frames" / (std::string(name) + ".fits");
  ASSERT_TRUE(fs::exists(png));
  ASSERT_TRUE(fs::exists(fits));
  EXPECT_FALSE(fs::exists(options.out_dir / "sat1" / "frames" /
                          (std::to_string(s.first + 1) + ".png")));  // every = 2
  const cv::Mat png_pixels = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(png_pixels.type(), CV_16UC1);
  std::map<std::string, double> keys;
  const cv::Mat1w fits_pixels = ReadFits(fits, &keys);
  EXPECT_EQ(cv::countNonZero(png_pixels != fits_pixels), 0);
  // And both equal a fresh render of the frame.
  const Frame frame = s.renderer->Render(0, s.first + 2);
  EXPECT_EQ(cv::countNonZero(png_pixels != frame.pixels), 0);
  EXPECT_EQ(keys["BZERO"], 32768.0);
  EXPECT_EQ(keys["T_S"], frame.t_s);
  EXPECT_EQ(keys["FRAME"], static_cast<double>(s.first + 2));
  EXPECT_EQ(keys["EXPTIME"], Paper().config.detector.integration_time_s);
  EXPECT_EQ(keys["PSFSIG"], Paper().config.optics.psf_sigma_px);
  EXPECT_EQ(keys["SAT_X"], s.cameras[0].position_ecef.x());
  EXPECT_EQ(keys["CFE11"], s.cameras[0].cam_from_ecef(0, 0));
  EXPECT_EQ(keys["CY"], s.cameras[0].intrinsics[3]);
  EXPECT_EQ(keys["CAMERA_IS_SAT1"], 1.0);

  // truth.csv: the contract's columns, one row per written frame.
  const CsvTable truth = CsvTable::Read(options.out_dir / "sat1" / "truth.csv");
  EXPECT_EQ(truth.header(), TruthCsvHeader());
  ASSERT_EQ(truth.rows(), 2u);
  const FrameTruth t = s.renderer->Truth(0, s.first + 2);
  EXPECT_EQ(truth.Integer(1, truth.Column("frame")), s.first + 2);
  EXPECT_NEAR(truth.Number(1, truth.Column("centroid_u_px")), t.centroid_px.x(), 1e-7);
  EXPECT_NEAR(truth.Number(1, truth.Column("signal_e")) / t.signal_e, 1.0, 1e-7);
  EXPECT_EQ(truth.Text(1, truth.Column("phase")), "midcourse");
  EXPECT_EQ(truth.Integer(1, truth.Column("visible")), 1);

  // cameras.yaml: still readable by sim, and with the sensor block.
  const auto cameras = sim::ReadCamerasYaml(options.out_dir / "cameras.yaml");
  ASSERT_EQ(cameras.size(), 2u);
  EXPECT_EQ(cameras[1].intrinsics[2], s.cameras[1].intrinsics[2]);
  const YAML::Node yaml = YAML::LoadFile((options.out_dir / "cameras.yaml").string());
  const YAML::Node sensor = yaml["cameras"][0]["sensor"];
  for (const char* key : {"psf_sigma_px", "gain_e_per_dn", "read_noise_e", "bias_dn", "adc_bits",
                          "full_well_e", "integration_time_s"}) {
    EXPECT_TRUE(sensor[key].IsDefined()) << key;
  }
  EXPECT_EQ(sensor["adc_bits"].as<int>(), 14);
  EXPECT_EQ(sensor["psf_sigma_px"].as<double>(), 0.7);

  const YAML::Node manifest = YAML::LoadFile((options.out_dir / "manifest.yaml").string());
  EXPECT_EQ(manifest["seed"].as<std::uint64_t>(), Paper().scenario.seed);
  EXPECT_TRUE(manifest["irtrack_version"].IsDefined());
  EXPECT_TRUE(manifest["pixel_convention"].IsDefined());
  EXPECT_EQ(manifest["frames"]["every"].as<int>(), 2);
  EXPECT_EQ(manifest["render"]["optics"]["psf_sigma_px"].as<double>(), 0.7);
  EXPECT_EQ(manifest["scenario"]["scenario"]["name"].as<std::string>(), Paper().scenario.name);
  // No staging directory is left behind.
  for (const auto& entry : fs::directory_iterator(tmp.path())) {
    EXPECT_EQ(entry.path().filename(), "ds");
  }
}

std::string Bytes(const fs::path& path) { return ReadFile(path); }

// Every file under `a` has the same bytes under `b`; returns how many.
int ExpectSameFiles(const fs::path& a, const fs::path& b, const std::string& what) {
  int compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    const fs::path relative = fs::relative(entry.path(), a);
    EXPECT_TRUE(fs::exists(b / relative)) << relative << what;
    if (!fs::exists(b / relative)) continue;
    EXPECT_EQ(Bytes(entry.path()), Bytes(b / relative)) << relative << what;
    ++compared;
  }
  return compared;
}

TEST(WriteDataset, BytesDoNotDependOnTheThreadCount) {
  const SmallDataset s = MakeSmall();
  testutil::TempDir tmp;
  DatasetOptions options;
  options.write_fits = true;
  options.first_frame = s.first - 3;
  options.end_frame = s.first + 5;
  options.threads = 1;
  options.out_dir = tmp.path() / "one";
  WriteDataset(*s.renderer, options);
  options.threads = 3;
  options.out_dir = tmp.path() / "three";
  WriteDataset(*s.renderer, options);
  EXPECT_GE(ExpectSameFiles(tmp.path() / "one", tmp.path() / "three", ""), 2 * 8 * 2 + 2);
}

TEST(WriteDataset, ExistingOutputDirectoryIsAnErrorAndIsLeftAlone) {
  const SmallDataset s = MakeSmall();
  testutil::TempDir tmp;
  const fs::path out = tmp.path() / "exists";
  fs::create_directories(out);
  std::ofstream(out / "keep.txt") << "mine";
  DatasetOptions options;
  options.out_dir = out;
  options.first_frame = s.first;
  options.end_frame = s.first + 1;
  try {
    WriteDataset(*s.renderer, options);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("exists: output directory already exists"));
  }
  EXPECT_EQ(ReadFile(out / "keep.txt"), "mine");
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 1);
}

TEST(WriteDataset, UnwritablePathIsAnErrorAndLeavesNothing) {
  const SmallDataset s = MakeSmall();
  testutil::TempDir tmp;
  std::ofstream(tmp.path() / "a_file") << "x";
  DatasetOptions options;
  options.out_dir = tmp.path() / "a_file" / "ds";  // the parent is a regular file
  options.first_frame = s.first;
  options.end_frame = s.first + 1;
  EXPECT_THROW(WriteDataset(*s.renderer, options), InputError);
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 1);
  if (::geteuid() != 0) {  // root can write anywhere
    fs::create_directories(tmp.path() / "ro");
    fs::permissions(tmp.path() / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    options.out_dir = tmp.path() / "ro" / "ds";
    EXPECT_THROW(WriteDataset(*s.renderer, options), InputError);
    fs::permissions(tmp.path() / "ro", fs::perms::owner_all);
  }
}

TEST(WriteDataset, BadSelectionsAreConfigErrorsBeforeAnythingIsWritten) {
  const SmallDataset s = MakeSmall();
  testutil::TempDir tmp;
  DatasetOptions options;
  options.out_dir = tmp.path() / "ds";
  options.every = 0;
  EXPECT_THROW(WriteDataset(*s.renderer, options), ConfigError);
  options.every = 1;
  options.first_frame = 1000000;
  try {
    WriteDataset(*s.renderer, options);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("--frames: the selection contains no frame"));
  }
  options.first_frame = 5;
  options.end_frame = 5;
  EXPECT_THROW(WriteDataset(*s.renderer, options), ConfigError);
  options.end_frame = 6;
  options.write_png = false;
  EXPECT_THROW(WriteDataset(*s.renderer, options), ConfigError);
  EXPECT_FALSE(fs::exists(options.out_dir));
}

// Every format and compression holds the renderer's counts, read back by
// the detector's readers (PNG, plain and tile-compressed FITS, HDF5).
TEST(WriteDataset, EveryFormatHoldsTheSameCounts) {
  const SmallDataset s = MakeSmall();
  testutil::TempDir tmp;
  DatasetOptions options;
  options.first_frame = s.first;
  options.end_frame = s.first + 3;
  std::map<std::string, fs::path> datasets;
  for (const char* variant : {"png_fits_hdf5", "rice", "gzip", "png0", "png6"}) {
    const std::string v = variant;
    options.out_dir = tmp.path() / v;
    ParseDatasetFormats(v == "png_fits_hdf5" ? "png,fits,hdf5" : (v == "rice" || v == "gzip") ? "fits" : "png",
                        &options);
    options.fits_compression = v == "rice"   ? FitsCompression::kRice
                               : v == "gzip" ? FitsCompression::kGzip
                                             : FitsCompression::kNone;
    options.png_compression = v == "png0" ? 0 : v == "png6" ? 6 : kDefaultPngCompression;
    WriteDataset(*s.renderer, options);
    datasets[v] = options.out_dir;
  }
  const fs::path h5 = datasets["png_fits_hdf5"] / "sat2" / "frames.h5";
  const std::vector<detect::FrameFile> slices = detect::ListFrames(datasets["png_fits_hdf5"] / "sat2" / "frames",
                                                                   detect::FrameFormat::kHdf5);
  ASSERT_EQ(slices.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const long long frame = s.first + k;
    const Frame truth = s.renderer->Render(1, frame);
    char name[32];
    std::snprintf(name, sizeof(name), "%06lld", frame);
    const std::string stem = std::string("sat2/frames/") + name;
    const std::map<std::string, fs::path> files = {
        {"png", datasets["png_fits_hdf5"] / (stem + ".png")},
        {"fits", datasets["png_fits_hdf5"] / (stem + ".fits")},
        {"rice", datasets["rice"] / (stem + ".fits")},
        {"gzip", datasets["gzip"] / (stem + ".fits")},
        {"png0", datasets["png0"] / (stem + ".png")},
        {"png6", datasets["png6"] / (stem + ".png")}};
    for (const auto& [what, path] : files) {
      const detect::LoadedFrame loaded = detect::ReadFrame(path);
      EXPECT_EQ(cv::countNonZero(loaded.image != truth.pixels), 0) << what << " frame " << frame;
      if (what != "png" && what.rfind("png", 0) != 0) {
        ASSERT_TRUE(loaded.t_s.has_value()) << what;
        EXPECT_EQ(*loaded.t_s, truth.t_s) << what;
      }
    }
    EXPECT_EQ(slices[k].index, frame);
    const detect::LoadedFrame slice = detect::ReadFrame(slices[k]);
    EXPECT_EQ(cv::countNonZero(slice.image != truth.pixels), 0) << "hdf5 frame " << frame;
    ASSERT_TRUE(slice.t_s.has_value());
    EXPECT_EQ(*slice.t_s, truth.t_s);
  }
  // Compression does what it says: Rice no larger than plain FITS. These
  // frames are small, so the header's blocks (time, WCS, sensor: written
  // twice in a tile-compressed file) are most of either file; a full
  // reference frame: 0.73 MB Rice against 2.47 MB (bench/dataset_bench.sh).
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld.fits", s.first);
  EXPECT_LE(fs::file_size(datasets["rice"] / "sat2" / "frames" / name),
            fs::file_size(datasets["png_fits_hdf5"] / "sat2" / "frames" / name));
  const YAML::Node manifest = YAML::LoadFile((datasets["rice"] / "manifest.yaml").string());
  EXPECT_EQ(manifest["fits_compression"].as<std::string>(), "rice");
  EXPECT_EQ(YAML::LoadFile((datasets["png_fits_hdf5"] / "manifest.yaml").string())["formats"].size(), 3u);

  // The HDF5 file's own tables and attributes.
  const hid_t file = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t truth_set = H5Dopen2(file, "truth", H5P_DEFAULT);
  ASSERT_GE(truth_set, 0);
  std::vector<Hdf5TruthRow> rows(3);
  const hid_t row_type = H5Dget_type(truth_set);
  EXPECT_EQ(H5Tget_nmembers(row_type), static_cast<int>(TruthCsvHeader().size()));
  for (size_t c = 0; c < TruthCsvHeader().size(); ++c) {
    char* member = H5Tget_member_name(row_type, static_cast<unsigned>(c));
    EXPECT_EQ(std::string(member), TruthCsvHeader()[c]);
    H5free_memory(member);
  }
  H5Tclose(row_type);
  H5Dclose(truth_set);
  double fx = 0.0, gain = 0.0;
  const hid_t fx_attr = H5Aopen(file, "fx_px", H5P_DEFAULT);
  H5Aread(fx_attr, H5T_NATIVE_DOUBLE, &fx);
  H5Aclose(fx_attr);
  const hid_t gain_attr = H5Aopen_by_name(file, "sensor", "gain_e_per_dn", H5P_DEFAULT, H5P_DEFAULT);
  H5Aread(gain_attr, H5T_NATIVE_DOUBLE, &gain);
  H5Aclose(gain_attr);
  EXPECT_EQ(fx, s.cameras[1].intrinsics[0]);
  EXPECT_EQ(gain, Paper().config.detector.gain_e_per_dn);
  H5Fclose(file);
}

TEST(WriteDataset, CompressedAndHdf5BytesDoNotDependOnTheThreadCount) {
  const SmallDataset s = MakeSmall();
  for (const FitsCompression compression : {FitsCompression::kRice, FitsCompression::kGzip}) {
    testutil::TempDir tmp;
    DatasetOptions options;
    ParseDatasetFormats("png,fits,hdf5", &options);
    options.fits_compression = compression;
    options.first_frame = s.first - 3;
    options.end_frame = s.first + 5;
    options.threads = 1;
    options.out_dir = tmp.path() / "one";
    WriteDataset(*s.renderer, options);
    options.threads = 2;
    options.out_dir = tmp.path() / "two";
    WriteDataset(*s.renderer, options);
    EXPECT_GE(ExpectSameFiles(tmp.path() / "one", tmp.path() / "two",
                              std::string(" (") + FitsCompressionName(compression) + ")"),
              2 * 8 * 2 + 2 + 2);
  }
}

TEST(ParseDatasetFormats, ListsAndBoth) {
  DatasetOptions options;
  ParseDatasetFormats("both", &options);
  EXPECT_TRUE(options.write_png && options.write_fits && !options.write_hdf5);
  ParseDatasetFormats("hdf5", &options);
  EXPECT_TRUE(!options.write_png && !options.write_fits && options.write_hdf5);
  ParseDatasetFormats("fits,hdf5", &options);
  EXPECT_TRUE(!options.write_png && options.write_fits && options.write_hdf5);
  try {
    ParseDatasetFormats("png,jpeg", &options);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("'jpeg' is not a format"));
  }
  EXPECT_THROW(ParseDatasetFormats("", &options), ConfigError);
  EXPECT_THROW(ParseFitsCompression("lzma"), ConfigError);
}

TEST(SelectedFrames, ClipsToEachCamerasFrames) {
  sim::SatelliteCamera camera;
  camera.num_frames = 10;
  DatasetOptions options;
  EXPECT_EQ(SelectedFrames(camera, options).size(), 10u);
  options.first_frame = 3;
  options.end_frame = 100;
  options.every = 3;
  EXPECT_EQ(SelectedFrames(camera, options), (std::vector<long long>{3, 6, 9}));
}

}  // namespace
}  // namespace irtrack::render
