// SPDX-License-Identifier: MIT
#include "estimate/trajectory_export.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "core/csv.h"
#include "core/units.h"
#include "estimate/impact.h"
#include "tests/estimate/estimate_fixture.h"

namespace irtrack::estimate {
namespace {

class ExportFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    const testutil::ReferenceWorld& world = testutil::PaperWorld();
    model_ = MakeDynamics(EstimationConfig{}, world.file.sim);
    epoch_s_ = world.truth.BurnoutTime() + 5.0;
    const sim::TrajectoryState s = world.truth.StateAt(epoch_s_);
    state_ << s.position_ecef, s.velocity_ecef;
    // A covariance with correlations: 30 m, 0.5 m/s and ln(drag) 0.1.
    Eigen::Matrix<double, 7, 7> a = Eigen::Matrix<double, 7, 7>::Identity();
    a.diagonal() << 30, 30, 30, 0.5, 0.5, 0.5, 0.1;
    a(3, 0) = 0.01;
    a(1, 4) = -0.2;
    covariance_ = a * a.transpose();
    end_s_ = epoch_s_ + 400.0;
  }
  sim::BallisticModel model_;
  double epoch_s_ = 0.0, end_s_ = 0.0;
  sim::Vector6<double> state_;
  Eigen::Matrix<double, 7, 7> covariance_;
};

TEST_F(ExportFixture, SamplesStartAtTheEpochEndAtTheEndAndPropagateTheCovariance) {
  const auto samples = SampleTrajectory(model_, epoch_s_, state_, 0.0, covariance_, end_s_ - 0.25, 10.0);
  ASSERT_EQ(samples.size(), 41u);  // epoch + 0, 10, ..., 390 and the end
  EXPECT_EQ(samples.front().t_s, epoch_s_);
  EXPECT_EQ(samples.back().t_s, end_s_ - 0.25);
  EXPECT_NEAR((samples.front().state - state_).norm(), 0.0, 1e-9);
  EXPECT_NEAR((samples.front().covariance - covariance_.topLeftCorner<6, 6>()).norm(), 0.0, 1e-9);
  // The covariance at 200 s against finite differences of the propagation.
  const TrajectorySample& mid = samples[20];
  Eigen::Matrix<double, 6, 7> j;
  const double h[7] = {1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3, 1e-4};
  for (int i = 0; i < 7; ++i) {
    sim::Vector6<double> plus = state_, minus = state_;
    double q_plus = 0.0, q_minus = 0.0;
    if (i < 6) {
      plus[i] += h[i];
      minus[i] -= h[i];
    } else {
      q_plus = h[i];
      q_minus = -h[i];
    }
    const auto a = sim::PropagateTo(model_, epoch_s_, plus, mid.t_s, std::exp(q_plus));
    const auto b = sim::PropagateTo(model_, epoch_s_, minus, mid.t_s, std::exp(q_minus));
    j.col(i) = (a - b) / (2.0 * h[i]);
  }
  const Eigen::Matrix<double, 6, 6> expected = j * covariance_ * j.transpose();
  for (int r = 0; r < 6; ++r) {
    EXPECT_NEAR(std::sqrt(mid.covariance(r, r)), std::sqrt(expected(r, r)), 1e-4 * std::sqrt(expected(r, r)));
  }
  EXPECT_GT(mid.covariance(0, 0), samples.front().covariance(0, 0));  // position grows with time
}

// A small OEM reader: what the structure must be for Orekit (CCSDS 502.0).
struct ParsedOem {
  std::map<std::string, std::string> keys;  // header and metadata
  std::vector<std::string> epochs;
  std::vector<sim::Vector6<double>> states;  // [km, km/s]
  std::vector<std::string> covariance_epochs;
  std::vector<Eigen::Matrix<double, 6, 6>> covariances;  // [km^2 ...]
};

ParsedOem ParseOem(const std::string& text) {
  ParsedOem oem;
  std::istringstream in(text);
  std::string line;
  enum { kHeader, kMeta, kData, kCovariance } section = kHeader;
  int row = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line.rfind("COMMENT", 0) == 0) continue;
    if (line == "META_START") { section = kMeta; continue; }
    if (line == "META_STOP") { section = kData; continue; }
    if (line == "COVARIANCE_START") { section = kCovariance; continue; }
    if (line == "COVARIANCE_STOP") { section = kData; continue; }
    const size_t eq = line.find(" = ");
    if (section == kHeader || section == kMeta) {
      EXPECT_NE(eq, std::string::npos) << line;
      oem.keys[line.substr(0, eq)] = line.substr(eq + 3);
    } else if (section == kData) {
      std::istringstream fields(line);
      std::string epoch;
      sim::Vector6<double> x;
      fields >> epoch;
      for (int i = 0; i < 6; ++i) fields >> x[i];
      EXPECT_TRUE(fields) << line;
      oem.epochs.push_back(epoch);
      oem.states.push_back(x);
    } else if (eq != std::string::npos) {
      if (line.rfind("EPOCH", 0) == 0) {
        oem.covariance_epochs.push_back(line.substr(eq + 3));
        oem.covariances.emplace_back(Eigen::Matrix<double, 6, 6>::Zero());
        row = 0;
      }
    } else {
      std::istringstream fields(line);
      for (int c = 0; c <= row; ++c) {
        double v = 0.0;
        fields >> v;
        oem.covariances.back()(row, c) = oem.covariances.back()(c, row) = v;
      }
      EXPECT_TRUE(fields) << line;
      ++row;
    }
  }
  return oem;
}

TEST_F(ExportFixture, TheOemReadsBackAsTheTrajectoryCsv) {
  const auto samples = SampleTrajectory(model_, epoch_s_, state_, 0.0, covariance_, end_s_, 1.0);
  const UtcTime epoch = ParseUtc("2030-01-01T00:00:00Z", "test");
  const std::string csv_text = TrajectoryCsv(samples, epoch);
  const ParsedOem oem = ParseOem(OemText(samples, epoch, {"paper", "paper/subpixel", "a test"}));
  EXPECT_EQ(oem.keys.at("CCSDS_OEM_VERS"), "2.0");
  EXPECT_EQ(oem.keys.at("REF_FRAME"), "ITRF");
  EXPECT_EQ(oem.keys.at("CENTER_NAME"), "EARTH");
  EXPECT_EQ(oem.keys.at("TIME_SYSTEM"), "UTC");
  EXPECT_EQ(oem.keys.at("OBJECT_ID"), "paper/subpixel");
  EXPECT_EQ(oem.keys.count("CREATION_DATE"), 1u);
  ASSERT_EQ(oem.states.size(), samples.size());
  ASSERT_EQ(oem.covariances.size(), samples.size());
  EXPECT_EQ(oem.keys.at("START_TIME"), oem.epochs.front());
  EXPECT_EQ(oem.keys.at("STOP_TIME"), oem.epochs.back());

  const std::string path = ::testing::TempDir() + "/trajectory.csv";
  { std::ofstream(path) << csv_text; }
  const CsvTable csv = CsvTable::Read(path);
  ASSERT_EQ(csv.rows(), samples.size());
  const char* state_columns[] = {"x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"};
  const char* sigma_columns[] = {"sigma_x_m", "sigma_y_m", "sigma_z_m"};
  for (size_t r = 0; r < csv.rows(); ++r) {
    std::string utc = csv.Text(r, csv.Column("utc"));
    ASSERT_EQ(utc.back(), 'Z');
    utc.pop_back();
    EXPECT_EQ(oem.epochs[r], utc);
    EXPECT_EQ(oem.covariance_epochs[r], utc);
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(1e3 * oem.states[r][i], csv.Number(r, csv.Column(state_columns[i])), 1e-5);
    }
    for (int i = 0; i < 3; ++i) {
      const double sigma_m = csv.Number(r, csv.Column(sigma_columns[i]));
      EXPECT_NEAR(1e3 * std::sqrt(oem.covariances[r](i, i)), sigma_m, 1e-6 * sigma_m);
    }
  }
  // t = epoch_s_ after 2030-01-01T00:00:00 UTC.
  EXPECT_EQ(oem.epochs.front(), epoch.Plus(epoch_s_).Iso(6).substr(0, 26));
}

TEST(EllipseRing, VerticesLieOnTheConfidenceContourCounterClockwise) {
  GroundRegion r;
  r.centre = sim::GeodeticFromDegrees(39.5, 7.25, 0.0);
  r.covariance_en << 900.0 * 900.0, 0.6 * 900.0 * 300.0, 0.6 * 900.0 * 300.0, 300.0 * 300.0;
  const std::vector<Eigen::Vector2d> ring = EllipseRing(r, 0.9, 36);
  ASSERT_EQ(ring.size(), 37u);
  EXPECT_EQ(ring.front(), ring.back());
  const double k2 = -2.0 * std::log(0.1);
  double area = 0.0;
  for (size_t i = 0; i + 1 < ring.size(); ++i) {
    const Eigen::Vector3d p = sim::EcefFromGeodetic(sim::GeodeticFromDegrees(ring[i].y(), ring[i].x(), 0.0));
    const Eigen::Vector2d en = EastNorthOffset(r.centre, p);
    EXPECT_NEAR(en.dot(r.covariance_en.inverse() * en), k2, 1e-3 * k2);
    area += ring[i].x() * ring[i + 1].y() - ring[i + 1].x() * ring[i].y();
  }
  EXPECT_GT(area, 0.0);  // counter-clockwise (RFC 7946's exterior ring)
  const std::string geojson = RegionsGeoJson({r}, ParseUtc("2030-01-01T00:00:00Z", "t"), "test");
  EXPECT_NE(geojson.find("\"type\": \"FeatureCollection\""), std::string::npos);
  EXPECT_NE(geojson.find("\"confidence\": 0.90"), std::string::npos);
  const std::string kml = RegionsKml({r}, ParseUtc("2030-01-01T00:00:00Z", "t"), "a <test> & more");
  EXPECT_NE(kml.find("<name>a &lt;test&gt; &amp; more</name>"), std::string::npos);
}

}  // namespace
}  // namespace irtrack::estimate
