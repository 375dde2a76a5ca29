// SPDX-License-Identifier: MIT
#include "report/run_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/error.h"
#include "core/output_dir.h"
#include "tests/testutil/testutil.h"

namespace irtrack::report {
namespace {

namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

constexpr char kTrajectoryHeader[] = "t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,lat_deg,lon_deg,alt_m,phase,mass_kg,thrust_n\n";

TEST(ReadTrajectoryCsv, ReadsTheTruthColumns) {
  testutil::TempDir dir;
  const fs::path path = dir.path() / "trajectory.csv";
  WriteFileAtomically(path, std::string(kTrajectoryHeader) +
                                "0,1,2,3,4,5,6,36,2,0,boost,18000,1\n"
                                "0.5,7,8,9,10,11,12,36.1,2.1,100,boost,17000,1\n");
  const std::vector<TruthSample> t = ReadTrajectoryCsv(path);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].t_s, 0.5);
  EXPECT_EQ(t[1].state_ecef[0], 7.0);
  EXPECT_EQ(t[1].state_ecef[5], 12.0);
  EXPECT_EQ(t[1].lat_deg, 36.1);
  EXPECT_EQ(t[1].alt_m, 100.0);
  EXPECT_EQ(t[0].phase, "boost");
}

TEST(ReadTrajectoryCsv, ErrorsNameTheFileAndWhatWasExpected) {
  testutil::TempDir dir;
  const fs::path path = dir.path() / "trajectory.csv";
  EXPECT_NE(ErrorOf([&] { ReadTrajectoryCsv(path); }).find("trajectory.csv: missing; expected the truth trajectory"),
            std::string::npos);
  WriteFileAtomically(path, "t_s,x_m\n0,1\n1,2\n");
  EXPECT_NE(ErrorOf([&] { ReadTrajectoryCsv(path); }).find("y_m"), std::string::npos);
  WriteFileAtomically(path, std::string(kTrajectoryHeader) + "0,1,2,3,4,5,6,36,2,0,boost,1,1\n0,x,2,3,4,5,6,36,2,0,boost,1,1\n");
  const std::string garbled = ErrorOf([&] { ReadTrajectoryCsv(path); });
  EXPECT_NE(garbled.find("trajectory.csv:3"), std::string::npos) << garbled;
  WriteFileAtomically(path, std::string(kTrajectoryHeader) + "1,1,2,3,4,5,6,36,2,0,boost,1,1\n0,1,2,3,4,5,6,36,2,0,boost,1,1\n");
  EXPECT_NE(ErrorOf([&] { ReadTrajectoryCsv(path); }).find("t_s must increase"), std::string::npos);
}

TEST(ReadApparentTrackCsv, ReadsVisibility) {
  testutil::TempDir dir;
  const fs::path path = dir.path() / "track.csv";
  WriteFileAtomically(path, "frame,t_s,u_px,v_px,in_fov,visible,range_m\n0,0,1.5,2.5,1,0,3e7\n1,0.5,1.6,2.6,1,1,3e7\n");
  const std::vector<ApparentPoint> t = ReadApparentTrackCsv(path);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_FALSE(t[0].visible);
  EXPECT_TRUE(t[1].visible);
  EXPECT_EQ(t[1].pixel, Eigen::Vector2d(1.6, 2.6));
  WriteFileAtomically(path, "frame,t_s,u_px,v_px,in_fov,visible,range_m\n0,0,1.5,2.5,1,maybe,3e7\n");
  EXPECT_NE(ErrorOf([&] { ReadApparentTrackCsv(path); }).find("'visible' must be 0 or 1"), std::string::npos);
}

TEST(ReadDetectedPointsCsv, DetectionsAndTracks) {
  testutil::TempDir dir;
  WriteFileAtomically(dir.path() / "d.csv", "frame,t_s,u_px,v_px,sigma_u_px,sigma_v_px,cov_uv_px2,flux_e,snr,flags\n"
                                            "3,1.5,10,20,0.3,0.3,0,100,20,0\n");
  WriteFileAtomically(dir.path() / "t.csv", "track_id,frame,t_s,u_px,v_px,sigma_u_px,sigma_v_px,cov_uv_px2,flux_e,snr\n"
                                            "2,3,1.5,10,20,0.3,0.3,0,100,20\n");
  const std::vector<DetectedPoint> d = ReadDetectedPointsCsv(dir.path() / "d.csv");
  const std::vector<DetectedPoint> t = ReadDetectedPointsCsv(dir.path() / "t.csv");
  ASSERT_EQ(d.size(), 1u);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(d[0].track_id, -1);
  EXPECT_EQ(t[0].track_id, 2);
  EXPECT_EQ(t[0].frame, 3);
  EXPECT_EQ(t[0].pixel, Eigen::Vector2d(10, 20));
}

TEST(ReadRunDir, NamesTheMissingFile) {
  testutil::TempDir dir;
  EXPECT_FALSE(LooksLikeRunDir(dir.path()));
  fs::create_directories(dir.path() / "truth");
  WriteFileAtomically(dir.path() / "truth" / "trajectory.csv", kTrajectoryHeader);
  WriteFileAtomically(dir.path() / "estimate.yaml", "schema_version: 1\n");
  EXPECT_TRUE(LooksLikeRunDir(dir.path()));
  const std::string e = ErrorOf([&] { ReadRunDir(dir.path()); });
  EXPECT_NE(e.find("scenario.yaml: missing; expected the run's scenario"), std::string::npos) << e;
}

TEST(EllipsePoints, AxesAndAzimuth) {
  std::vector<double> e, n;
  // Major axis 3 at azimuth 90 deg (east), minor 1, about (10, 20).
  EllipsePoints(10.0, 20.0, 3.0, 1.0, 90.0, 8, &e, &n);
  ASSERT_EQ(e.size(), 9u);
  EXPECT_NEAR(e[0], 13.0, 1e-12);
  EXPECT_NEAR(n[0], 20.0, 1e-12);
  EXPECT_NEAR(e[8], e[0], 1e-12);  // closed
  EXPECT_NEAR(n[8], n[0], 1e-12);
  for (size_t i = 0; i < e.size(); ++i) {
    const double x = (e[i] - 10.0) / 3.0, y = (n[i] - 20.0) / 1.0;  // east = major, north = minor here
    EXPECT_NEAR(x * x + y * y, 1.0, 1e-12);
  }
  // Azimuth 0: the major axis points north.
  EllipsePoints(0.0, 0.0, 3.0, 1.0, 0.0, 4, &e, &n);
  EXPECT_NEAR(e[0], 0.0, 1e-12);
  EXPECT_NEAR(n[0], 3.0, 1e-12);
}

// A Table III block as apps::RunSummaryText prints it (fixed-width columns).
constexpr char kSummary[] =
    "scenario smoke\n"
    "  time: total 20 s\n"
    "\n"
    "Table III (errors at the epoch, detected burn-out + margin; ECEF):\n"
    "quantity               irtrack subpixel  irtrack paper  paper (published)  \n"
    "rms residual [px]      0.030             0.063          1.051 (cost)       \n"
    "z_e error [m]          3.4               4.7            -                  \n"
    "CEP50 / CEP90 [km]     0.025 / 0.059     0.012 / 0.029  -                  \n"
    "vz_e error [m/s]       0.001             -0.019         84.579 (unlabelled)\n"
    "estimate time [s]      1.358             1.037          -\n";

TEST(ParseSummaryTable, SlicesAtTheHeaderColumns) {
  const TextTable t = ParseSummaryTable(kSummary, "run_summary.txt");
  EXPECT_EQ(t.title, "Table III (errors at the epoch, detected burn-out + margin; ECEF):");
  EXPECT_EQ(t.header, (std::vector<std::string>{"quantity", "irtrack subpixel", "irtrack paper", "paper (published)"}));
  ASSERT_EQ(t.rows.size(), 5u);
  EXPECT_EQ(t.rows[0], (std::vector<std::string>{"rms residual [px]", "0.030", "0.063", "1.051 (cost)"}));
  EXPECT_EQ(t.rows[2], (std::vector<std::string>{"CEP50 / CEP90 [km]", "0.025 / 0.059", "0.012 / 0.029", "-"}));
  EXPECT_EQ(t.rows[3][3], "84.579 (unlabelled)");
  EXPECT_EQ(t.rows[4][3], "-");
  EXPECT_NE(t.rest.find("time: total 20 s"), std::string::npos);
}

TEST(ParseSummaryTable, NoTableAndMisalignedRows) {
  EXPECT_TRUE(ParseSummaryTable("just text\n", "s.txt").header.empty());
  const std::string misaligned = "Table III (x):\nquantity   a      b\nrow        1234567 2\n";
  EXPECT_NE(ErrorOf([&] { ParseSummaryTable(misaligned, "s.txt"); }).find("s.txt:3: Table III row does not line up"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ParseSummaryTable("Table III (x):\n", "s.txt"); }).find("without a header"),
            std::string::npos);
}

// The propagation along the truth: with the truth made by the same model
// from the same state, the error is zero and the covariance at the epoch is
// the stored one.
TEST(PropagateEstimate, ZeroErrorOnItsOwnTrajectoryAndTheCovarianceCarried) {
  sim::BallisticModel model;  // vacuum, rotating Earth, J2..J8
  sim::Vector6<double> x0;
  x0 << 5190186.4, 214396.3, 3790099.5, 820.9, 1458.4, 2410.4;  // paper.yaml's burn-out
  std::vector<TruthSample> truth;
  for (int i = 0; i <= 40; ++i) {
    TruthSample s;
    s.t_s = 80.0 + 5.0 * i;
    s.state_ecef = sim::PropagateTo(model, 80.0, x0, s.t_s);
    truth.push_back(s);
  }
  estimate::StoredEstimate e;
  e.usable = true;
  e.epoch_s = 90.0;
  e.state = sim::PropagateTo(model, 80.0, x0, 90.0);
  e.full_covariance.setZero();
  e.full_covariance.diagonal() << 100.0, 400.0, 900.0, 1.0, 4.0, 9.0, 0.0;
  const PropagatedEstimate p = PropagateEstimate(e, model, truth, 200.0);
  ASSERT_EQ(p.t_s.size(), 23u);  // 90, 95, ..., 200
  EXPECT_EQ(p.t_s.front(), 90.0);
  EXPECT_EQ(p.t_s.back(), 200.0);
  for (size_t i = 0; i < p.t_s.size(); ++i) {
    // Same steps from a different start time: RK4 differences of ~1e-7 m.
    EXPECT_LT(p.position_error_m[i].norm(), 1e-4) << p.t_s[i];
    EXPECT_LT(p.velocity_error_mps[i].norm(), 1e-6) << p.t_s[i];
  }
  EXPECT_THAT(p.position_sigma_m.front(), testutil::EigenNear(Eigen::Vector3d(10, 20, 30), 1e-9));
  EXPECT_THAT(p.velocity_sigma_mps.front(), testutil::EigenNear(Eigen::Vector3d(1, 2, 3), 1e-9));
  // Velocity uncertainty spreads into position: after 110 s, sigma_x is at
  // least what the velocity alone gives (~110 s x 1 m/s) and grows.
  EXPECT_GT(p.position_sigma_m.back().x(), 100.0);
  e.usable = false;
  EXPECT_TRUE(PropagateEstimate(e, model, truth, 200.0).t_s.empty());
}

}  // namespace
}  // namespace irtrack::report
