// SPDX-License-Identifier: MIT
// Files of `irtrack simulate`: trajectory.csv, events.yaml, cameras.yaml
// (written and read back exactly), track.csv and the printed summary,
// including the plain statement for a camera that never sees the target.
#include "sim/truth_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>

#include "core/csv.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "core/units.h"
#include "tests/sim/sim_fixtures.h"
#include "tests/testutil/testutil.h"

namespace irtrack::sim {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::PaperCameras;
using testing::PaperScenario;
using testing::PaperTruth;
using testutil::EigenNear;

TEST(TrajectoryCsv, TenHertzRowsFromLaunchToImpact) {
  const TruthTrajectory& truth = PaperTruth();
  const CsvTable table = CsvTable::Parse(TrajectoryCsv(truth, 10.0), "trajectory.csv");
  EXPECT_EQ(table.header(), (std::vector<std::string>{"t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps",
                                                       "lat_deg", "lon_deg", "alt_m", "phase", "mass_kg",
                                                       "thrust_n"}));
  const size_t expected_rows = static_cast<size_t>(std::ceil(truth.ImpactTime() * 10.0)) + 1;
  ASSERT_EQ(table.rows(), expected_rows);
  for (size_t i = 0; i + 1 < table.rows(); i += 997) {
    const double t = table.Number(i, table.Column("t_s"));
    EXPECT_NEAR(t, 0.1 * static_cast<double>(i), 1e-9);
    const TrajectoryState s = truth.StateAt(t);
    const Eigen::Vector3d p(table.Number(i, 1), table.Number(i, 2), table.Number(i, 3));
    EXPECT_THAT(p, EigenNear(s.position_ecef, 1e-4));  // 12 significant digits of ~5e6 m
    const Geodetic g = GeodeticFromEcef(s.position_ecef);
    EXPECT_NEAR(table.Number(i, table.Column("lat_deg")), RadToDeg(g.latitude_rad), 1e-8);
    EXPECT_NEAR(table.Number(i, table.Column("alt_m")), g.height_m, 1e-3);
    EXPECT_EQ(table.Text(i, table.Column("phase")), PhaseName(s.phase));
  }
  const size_t last = table.rows() - 1;
  // t_s is written with 10 significant digits: 5e-10 relative.
  EXPECT_NEAR(table.Number(last, 0), truth.ImpactTime(), 5e-10 * truth.ImpactTime());
  EXPECT_EQ(table.Text(last, table.Column("phase")), "terminal");
  EXPECT_EQ(table.Text(0, table.Column("phase")), "boost");
}

TEST(EventsYaml, AllFiveEventsWithTimeAndState) {
  const TruthTrajectory& truth = PaperTruth();
  const YAML::Node root = YAML::Load(EventsYaml(truth));
  EXPECT_EQ(root["schema_version"].as<int>(), 1);
  // paper.yaml's seed draws a C_D dispersion (vehicle.cd_dispersion_log_sigma).
  EXPECT_NE(truth.cd_scale(), 1.0);
  EXPECT_NEAR(root["cd_scale"].as<double>(), truth.cd_scale(), 1e-11);  // 12 significant digits
  for (const char* name : {"launch", "burnout", "apogee", "terminal", "impact"}) {
    const YAML::Node e = root["events"][name];
    ASSERT_TRUE(e) << name;
    EXPECT_NEAR(e["t_s"].as<double>(), truth.Event(name).state.t_s, 1e-9) << name;
    EXPECT_EQ(e["position_ecef_m"].size(), 3u);
    EXPECT_EQ(e["velocity_ecef_mps"].size(), 3u);
    for (const char* key : {"lat_deg", "lon_deg", "alt_m", "speed_mps", "mass_kg"}) EXPECT_TRUE(e[key]) << key;
  }
  EXPECT_NEAR(root["events"]["impact"]["alt_m"].as<double>(), 0.0, 1e-3);
}

TEST(CamerasYaml, RoundTripIsExact) {
  const testutil::TempDir dir;
  const std::vector<SatelliteCamera>& cameras = PaperCameras();
  YAML::Node extra;
  extra["sensor"]["gain_e_per_dn"] = 40.0;
  WriteFileAtomically(dir.path() / "cameras.yaml", CamerasYaml(cameras, {extra, extra}));
  const std::vector<SatelliteCamera> back = ReadCamerasYaml(dir.path() / "cameras.yaml");
  ASSERT_EQ(back.size(), cameras.size());
  for (size_t i = 0; i < cameras.size(); ++i) {
    EXPECT_EQ(back[i].id, cameras[i].id);
    EXPECT_EQ(back[i].position_ecef, cameras[i].position_ecef);  // 17 digits: bit-exact
    EXPECT_EQ(back[i].cam_from_ecef, cameras[i].cam_from_ecef);
    EXPECT_EQ(back[i].intrinsics, cameras[i].intrinsics);
    EXPECT_EQ(back[i].width_px, cameras[i].width_px);
    EXPECT_EQ(back[i].height_px, cameras[i].height_px);
    EXPECT_EQ(back[i].frame_rate_hz, cameras[i].frame_rate_hz);
    EXPECT_EQ(back[i].first_frame_s, cameras[i].first_frame_s);
    EXPECT_EQ(back[i].num_frames, cameras[i].num_frames);
  }
  // Rows of cam_from_ecef are the camera axes in ECEF (the file's contract).
  const YAML::Node root = YAML::LoadFile((dir.path() / "cameras.yaml").string());
  const YAML::Node z = root["cameras"][0]["cam_from_ecef"][2];
  EXPECT_EQ(z[0].as<double>(), cameras[0].cam_from_ecef(2, 0));
  EXPECT_EQ(root["cameras"][1]["sensor"]["gain_e_per_dn"].as<double>(), 40.0);
  EXPECT_THROW(CamerasYaml(cameras, {extra}), std::logic_error);
}

TEST(ReadCamerasYaml, ErrorsNameTheFileAndKey) {
  const testutil::TempDir dir;
  EXPECT_THROW(ReadCamerasYaml(dir.path() / "cameras.yaml"), InputError);
  std::string text = CamerasYaml(PaperCameras());
  const size_t at = text.find("fx_px");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 5, "fq_px");
  WriteFileAtomically(dir.path() / "bad.yaml", text);
  try {
    ReadCamerasYaml(dir.path() / "bad.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.yaml:"));
    EXPECT_THAT(e.what(), HasSubstr("cameras[0].fx_px: is required but missing"));
  }
  // A matrix that is not a rotation.
  std::vector<SatelliteCamera> skewed = PaperCameras();
  skewed[0].cam_from_ecef(0, 0) += 1e-3;
  WriteFileAtomically(dir.path() / "skew.yaml", CamerasYaml(skewed));
  EXPECT_THROW(ReadCamerasYaml(dir.path() / "skew.yaml"), ConfigError);
}

TEST(TrackCsv, ColumnsAndNanForPointsBehindTheCamera) {
  std::vector<TrackPoint> track(2);
  track[0].frame = 0;
  track[0].t_s = 0.043;
  track[0].pixel = {100.25, 200.5};
  track[0].in_front = track[0].in_fov = track[0].visible = true;
  track[0].range_m = 3.75e7;
  track[1].frame = 1;
  track[1].in_front = false;
  const CsvTable table = CsvTable::Parse(TrackCsv(track), "track.csv");
  EXPECT_EQ(table.header(), (std::vector<std::string>{"frame", "t_s", "u_px", "v_px", "in_fov", "visible", "range_m"}));
  EXPECT_EQ(table.Number(0, 2), 100.25);
  EXPECT_EQ(table.Integer(0, 5), 1);
  EXPECT_TRUE(std::isnan(table.Number(1, 2, /*allow_nan=*/true)));
  EXPECT_EQ(table.Integer(1, 4), 0);
}

TEST(WriteSimulation, WritesEveryFileOfTheDataset) {
  const testutil::TempDir dir;
  WriteSimulation(dir.path(), PaperScenario(), PaperTruth(), PaperCameras());
  for (const char* file : {"truth/trajectory.csv", "truth/events.yaml", "cameras.yaml", "scenario.yaml", "sat1/track.csv",
                           "sat2/track.csv"}) {
    EXPECT_TRUE(fs::is_regular_file(dir.path() / file)) << file;
  }
  const CsvTable track = CsvTable::Read(dir.path() / "sat2" / "track.csv");
  EXPECT_EQ(static_cast<long long>(track.rows()), PaperCameras()[1].num_frames);
  EXPECT_NEAR(track.Number(0, track.Column("t_s")), 0.043, 1e-12);
  // Nothing temporary is left beside the files.
  for (const auto& entry : fs::recursive_directory_iterator(dir.path())) {
    EXPECT_THAT(entry.path().filename().string(), Not(HasSubstr(".tmp-")));
  }
}

TEST(SimulationSummary, ReportsRangeApogeeBurnoutAndVisibility) {
  const std::string summary = SimulationSummary(PaperScenario(), PaperTruth(), PaperCameras());
  EXPECT_THAT(summary, HasSubstr("ground range"));
  EXPECT_THAT(summary, HasSubstr("apogee"));
  EXPECT_THAT(summary, HasSubstr("burn-out         t = 80.00 s"));
  EXPECT_THAT(summary, HasSubstr("camera sat1:"));
  EXPECT_THAT(summary, HasSubstr("camera sat2:"));
  EXPECT_THAT(summary, HasSubstr("m/px"));
  EXPECT_THAT(summary, Not(HasSubstr("NEVER SEES")));
  // ~1 km per pixel at ~37,500 km: 37.5e6 m / 36665 px.
  EXPECT_THAT(summary, ::testing::ContainsRegex("1[0-9][0-9][0-9] m/px \\(u\\)"));
}

TEST(SimulationSummary, SaysPlainlyWhenACameraNeverSeesTheTarget) {
  std::vector<SatelliteCamera> cameras = PaperCameras();
  // Point sat2 at the South Atlantic: the flight is never in its field.
  cameras[1].cam_from_ecef =
      CamFromEcefLookAtGeodetic(cameras[1].position_ecef, GeodeticFromDegrees(-30.0, -10.0, 0.0));
  const std::string summary = SimulationSummary(PaperScenario(), PaperTruth(), cameras);
  EXPECT_THAT(summary, HasSubstr("camera sat2: "));
  EXPECT_THAT(summary, ::testing::ContainsRegex("camera sat2: [^\n]*NEVER SEES THE TARGET"));
  EXPECT_THAT(summary, Not(::testing::ContainsRegex("camera sat1: [^\n]*NEVER SEES")));
}

// Issue 25: a truth with flight dispersions records its draws in
// events.yaml and the summary prints them; without them neither changes.
TEST(EventsYaml, RecordsTheSeedsDrawsOnlyWhenTheFlightIsDispersed) {
  EXPECT_FALSE(YAML::Load(EventsYaml(PaperTruth()))["draws"]) << "paper.yaml disperses the C_D only";
  EXPECT_THAT(SimulationSummary(PaperScenario(), PaperTruth(), PaperCameras()), Not(HasSubstr("kick angle")));
  Scenario s = PaperScenario();
  s.vehicle.thrust_dispersion_fraction = 0.15;
  s.vehicle.burn_time_dispersion_fraction = 0.15;
  s.pitch_program.kick_angle_dispersion_rad = DegToRad(15.0);
  s.launch.azimuth_dispersion_rad = DegToRad(20.0);
  s.launch.site_dispersion_m = 50e3;
  const TruthTrajectory truth = SimulateScenario(s);
  const TruthDraws& d = truth.draws();
  ASSERT_TRUE(d.HasFlightDispersion());
  const YAML::Node draws = YAML::Load(EventsYaml(truth))["draws"];
  ASSERT_TRUE(draws);
  EXPECT_NEAR(draws["thrust_scale"].as<double>(), d.thrust_scale, 1e-11);  // 12 significant digits
  EXPECT_NEAR(draws["burn_time_scale"].as<double>(), d.burn_time_scale, 1e-11);
  EXPECT_NEAR(draws["kick_angle_deg"].as<double>(), RadToDeg(d.kick_angle_rad), 1e-9);
  EXPECT_NEAR(draws["azimuth_deg"].as<double>(), RadToDeg(d.azimuth_rad), 1e-9);
  EXPECT_NEAR(draws["launch_lat_deg"].as<double>(), RadToDeg(d.launch_site.latitude_rad), 1e-9);
  EXPECT_NEAR(draws["launch_lon_deg"].as<double>(), RadToDeg(d.launch_site.longitude_rad), 1e-9);
  EXPECT_NEAR(draws["site_offset_east_m"].as<double>(), d.site_offset_en_m.x(), 1e-6);
  EXPECT_NEAR(draws["site_offset_north_m"].as<double>(), d.site_offset_en_m.y(), 1e-6);
  const std::string summary = SimulationSummary(s, truth, BuildCameras(s, truth));
  for (const char* line : {"  thrust           x", "  burn time        x", "  kick angle       ",
                           "  launch azimuth   ", "  launch site      ("}) {
    EXPECT_THAT(summary, HasSubstr(line));
  }
}

}  // namespace
}  // namespace irtrack::sim
