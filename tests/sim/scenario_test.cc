// SPDX-License-Identifier: MIT
// Scenario files: every file in data/scenarios loads through the whole-file
// loader (unknown top-level keys rejected), paper.yaml is the paper's
// Table II, cross-field rules name their key, cameras are built as
// configured, and both paper cameras see the whole flight.
#include "sim/scenario.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "apps/scenario_file.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "core/units.h"
#include "tests/sim/sim_fixtures.h"
#include "tests/testutil/numeric_diff.h"
#include "tests/testutil/testutil.h"

namespace irtrack::sim {
namespace {

using ::testing::HasSubstr;
using testing::PaperCameras;
using testing::PaperScenario;
using testing::PaperTruth;
using testutil::EigenNear;
using testutil::PrintFigure;

std::string PaperText() { return ReadFile(testutil::DataPath("scenarios/paper.yaml")); }

// paper.yaml with one edit (which must apply exactly once).
std::string Edited(const std::string& from, const std::string& to) {
  std::string text = PaperText();
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "paper.yaml no longer contains '" << from << "'";
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "'" << from << "' is not unique";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string ParseError(const std::string& text) {
  try {
    ParseScenario(ConfigReader::FromString(text, "edited.yaml"));
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "the edited scenario was accepted";
  return "";
}

TEST(LoadScenarioFile, EveryShippedScenarioLoads) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(testutil::DataPath("scenarios"))) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW({
      const apps::ScenarioFile file = apps::LoadScenarioFile(entry.path().string());
      EXPECT_FALSE(file.sim.satellites.empty());
      const TruthTrajectory truth = SimulateScenario(file.sim);
      EXPECT_EQ(BuildCameras(file.sim, truth).size(), file.sim.satellites.size());
    });
    ++count;
  }
  EXPECT_GE(count, 1);
}

TEST(LoadScenarioFile, RejectsAnUnknownTopLevelKey) {
  const testutil::TempDir dir;
  const std::string path = (dir.path() / "typo.yaml").string();
  std::ofstream(path) << PaperText() << "\nline_of_sigth: {light_time: false}\n";
  try {
    apps::LoadScenarioFile(path);
    FAIL() << "a misspelt top-level section was accepted";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ":"));
    EXPECT_THAT(e.what(), HasSubstr("line_of_sigth: unknown key"));
  }
}

TEST(ParseScenario, PaperYamlIsTableII) {
  // Table II of the paper: satellite 1 at (0 deg, 4 deg, 36000 km),
  // satellite 2 at (0 deg, 0 deg, 36000 km); 1280 x 960 px, 2 x 1.6 deg, 10 Hz.
  const Scenario& s = PaperScenario();
  ASSERT_EQ(s.satellites.size(), 2u);
  const double lon[2] = {4.0, 0.0};
  for (int i = 0; i < 2; ++i) {
    const SatelliteConfig& sat = s.satellites[i];
    EXPECT_EQ(sat.position.latitude_rad, 0.0);
    EXPECT_EQ(sat.position.longitude_rad, DegToRad(lon[i]));
    EXPECT_EQ(sat.position.height_m, 36000e3);
    EXPECT_EQ(sat.camera.width_px, 1280);
    EXPECT_EQ(sat.camera.height_px, 960);
    EXPECT_EQ(sat.camera.fov_x_rad, DegToRad(2.0));
    EXPECT_EQ(sat.camera.fov_y_rad, DegToRad(1.6));
    EXPECT_EQ(sat.camera.frame_rate_hz, 10.0);
  }
  EXPECT_EQ(s.satellites[0].id, "sat1");
  EXPECT_NE(s.satellites[0].camera.first_frame_s, s.satellites[1].camera.first_frame_s);  // unsynchronised
  EXPECT_TRUE(s.line_of_sight.light_time);
  EXPECT_TRUE(s.line_of_sight.aberration);
  EXPECT_EQ(s.flight.terminal_altitude_m, 100e3);
  EXPECT_EQ(s.vehicle.cd.size(), s.vehicle.cd_mach.size());
  // The pitch program's cut-off defaults to burn-out.
  EXPECT_EQ(s.pitch_program.cutoff_time_s, s.vehicle.burn_time_s);
}

TEST(ParseScenario, CrossFieldRulesNameTheirKey) {
  EXPECT_THAT(ParseError(Edited("propellant_mass_kg: 14000.0", "propellant_mass_kg: 18000.0")),
              HasSubstr("vehicle.propellant_mass_kg: must be less than launch_mass_kg (18000)"));
  EXPECT_THAT(ParseError(Edited("cd:      [0.25, 0.27,", "cd:      [0.27,")),
              HasSubstr("vehicle.cd: must have as many entries as cd_mach (8)"));
  EXPECT_THAT(ParseError(Edited("cd_mach: [0.0, 0.8, 1.0,", "cd_mach: [0.0, 1.0, 0.8,")),
              HasSubstr("vehicle.cd_mach: must be strictly ascending"));
  EXPECT_THAT(ParseError(Edited("kick_duration_s: 12.0", "kick_duration_s: 75.0")),
              HasSubstr("pitch_program.kick_duration_s: vertical rise + kick must end before cut-off"));
  EXPECT_THAT(ParseError(Edited("  - id: sat2", "  - id: sat1")),
              HasSubstr("satellites[1].id: 'sat1' is used by another satellite"));
  EXPECT_THAT(ParseError(Edited("  - id: sat2", "  - id: ../sat2")),
              HasSubstr("satellites[1].id: must contain only letters"));
  EXPECT_THAT(ParseError(Edited("schema_version: 1", "schema_version: 2")),
              HasSubstr("schema_version: must be in [1, 1], got 2"));
}

TEST(ParseScenario, SingleFieldErrorsNameFileLineAndKey) {
  EXPECT_THAT(ParseError(Edited("fov_deg: [2.0, 1.6]\n      frame_rate_hz: 10.0\n      first_frame_s: 0.0\n",
                                "fov_deg: [-2.0, 1.6]\n      frame_rate_hz: 10.0\n      first_frame_s: 0.0\n")),
              HasSubstr("satellites[0].camera.fov_deg[0]: must be in [0.0001, 179], got -2.0"));
  EXPECT_THAT(ParseError(Edited("    longitude_deg: 0.0\n    altitude_m: 36000000.0",
                                "    longitude_deg: 0.0\n    altitude_m: -1000.0")),
              HasSubstr("satellites[1].altitude_m: must be in [100000, 1000000000], got -1000.0"));
  EXPECT_THAT(ParseError(Edited("thrust_vac_n: 446000.0", "thrust_vac_n: lots")),
              HasSubstr("vehicle.thrust_vac_n: must be a number, got 'lots'"));
  EXPECT_THAT(ParseError(Edited("  burn_time_s: 80.0\n", "")), HasSubstr("vehicle.burn_time_s: is required but missing"));
  EXPECT_THAT(ParseError(Edited("  aberration: true", "  aberation: true")),
              HasSubstr("line_of_sight.aberation: unknown key"));
  EXPECT_THAT(ParseError(Edited("azimuth_deg: 45.0", "azimuth_deg: .nan")), HasSubstr("launch.azimuth_deg: must be in"));
  const std::string mode = ParseError(Edited(
      "      pointing: {mode: look_at, latitude_deg: 39.0, longitude_deg: 6.0, altitude_m: 190000.0}\n  - id: sat2",
      "      pointing: {mode: stare, latitude_deg: 39.0, longitude_deg: 6.0, altitude_m: 190000.0}\n  - id: sat2"));
  EXPECT_THAT(mode, HasSubstr("edited.yaml:"));
  EXPECT_THAT(mode, HasSubstr("satellites[0].camera.pointing.mode: must be one of {look_at, pan_tilt, track_center}"));
}

TEST(BuildCameras, FramesRunFromTheFirstFrameToImpact) {
  const TruthTrajectory& truth = PaperTruth();
  for (const SatelliteCamera& c : PaperCameras()) {
    ASSERT_GT(c.num_frames, 0);
    EXPECT_LE(c.FrameTime(c.num_frames - 1), truth.ImpactTime());
    EXPECT_GT(c.FrameTime(c.num_frames), truth.ImpactTime());
    EXPECT_THAT(Eigen::MatrixXd(c.cam_from_ecef * c.cam_from_ecef.transpose()),
                EigenNear(Eigen::MatrixXd(Eigen::Matrix3d::Identity()), 1e-15));
  }
  EXPECT_EQ(PaperCameras()[1].first_frame_s, 0.043);
}

TEST(BuildCameras, PanTiltAndTrackCenterPointingModes) {
  const std::string stare =
      "      pointing: {mode: look_at, latitude_deg: 39.0, longitude_deg: 6.0, altitude_m: 190000.0}\n  - id: sat2";
  const Scenario pan = ParseScenario(ConfigReader::FromString(
      Edited(stare, "      pointing: {mode: pan_tilt, pan_deg: 0.0, tilt_deg: 0.0}\n  - id: sat2"), "pan.yaml"));
  const Scenario track = ParseScenario(
      ConfigReader::FromString(Edited(stare, "      pointing: {mode: track_center}\n  - id: sat2"), "track.yaml"));
  const TruthTrajectory& truth = PaperTruth();
  const SatelliteCamera nadir = BuildCameras(pan, truth)[0];
  EXPECT_THAT(Eigen::Vector3d(nadir.cam_from_ecef.row(2)), EigenNear(Eigen::Vector3d(-nadir.position_ecef.normalized()), 1e-15));
  // track_center stares at the mean of the truth samples.
  const SatelliteCamera centred = BuildCameras(track, truth)[0];
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const TrajectoryState& s : truth.samples()) mean += s.position_ecef;
  mean /= static_cast<double>(truth.samples().size());
  EXPECT_THAT(*centred.PixelFromDirection(mean - centred.position_ecef), EigenNear(Eigen::Vector2d(639.5, 479.5), 1e-9));
}

TEST(ApparentTrackPoint, BothPaperCamerasSeeTheWholeFlight) {
  const TruthTrajectory& truth = PaperTruth();
  const Scenario& s = PaperScenario();
  for (const SatelliteCamera& c : PaperCameras()) {
    long long visible = 0, before_launch = 0;
    double min_margin_px = 1e9;
    for (long long k = 0; k < c.num_frames; ++k) {
      const TrackPoint p = ApparentTrackPoint(c, truth, k, s.line_of_sight, s.earth_margin_m);
      ASSERT_TRUE(p.in_front) << k;
      ASSERT_TRUE(p.in_fov) << c.id << " frame " << k << " at " << p.pixel.transpose();
      min_margin_px = std::min({min_margin_px, p.pixel.x() + 0.5, c.width_px - 0.5 - p.pixel.x(),
                                p.pixel.y() + 0.5, c.height_px - 0.5 - p.pixel.y()});
      if (p.emit_time_s < truth.StartTime()) {
        // Light that left before launch: the first ~0.125 s of frames.
        ++before_launch;
        EXPECT_FALSE(p.visible);
        EXPECT_LT(p.t_s, 0.14);
        continue;
      }
      EXPECT_TRUE(p.visible) << c.id << " frame " << k;
      visible += p.visible ? 1 : 0;
    }
    PrintFigure(c.id + " frames in the FOV with the target visible (light emitted after launch)",
                100.0 * visible / (c.num_frames - before_launch), "%");
    PrintFigure(c.id + " frames whose light left before launch", static_cast<double>(before_launch));
    PrintFigure(c.id + " closest approach of the track to the image border", min_margin_px, "px");
    EXPECT_EQ(visible, c.num_frames - before_launch);
    EXPECT_LE(before_launch, 2);
  }
}

TEST(ApparentTrackPoint, ACameraPointedAwayNeverSeesTheTarget) {
  const Scenario away = ParseScenario(ConfigReader::FromString(
      Edited("      pointing: {mode: look_at, latitude_deg: 39.0, longitude_deg: 6.0, altitude_m: 190000.0}\n  - id: sat2",
             "      pointing: {mode: look_at, latitude_deg: -30.0, longitude_deg: 20.0, altitude_m: 0.0}\n  - id: sat2"),
      "away.yaml"));
  const TruthTrajectory& truth = PaperTruth();
  const SatelliteCamera c = BuildCameras(away, truth)[0];
  for (long long k = 0; k < c.num_frames; k += 10) {
    const TrackPoint p = ApparentTrackPoint(c, truth, k, away.line_of_sight, away.earth_margin_m);
    EXPECT_FALSE(p.in_fov);
    EXPECT_FALSE(p.visible);
  }
}

// vehicle.cd_dispersion_log_sigma: the truth's C_D is scaled by a lognormal
// draw of the seed, the same draw every time for one seed, with the
// configured spread over seeds; the parsed vehicle (what the estimator's
// ballistic-coefficient prior is built around) keeps the nominal table.
TEST(DispersedCdScale, IsOneWithoutADispersionAndLognormalOverSeedsWithOne) {
  Scenario s = PaperScenario();
  s.vehicle.cd_dispersion_log_sigma = 0.0;
  EXPECT_EQ(DispersedCdScale(s), 1.0);
  EXPECT_EQ(TruthVehicle(s).cd, s.vehicle.cd);
  s.vehicle.cd_dispersion_log_sigma = 0.3;
  const double first = DispersedCdScale(s);
  EXPECT_EQ(DispersedCdScale(s), first);
  double sum = 0.0, sum2 = 0.0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    s.seed = 1000 + k;
    const double x = std::log(DispersedCdScale(s));
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  PrintFigure("log C_D scale over 4000 seeds: mean", mean, "");
  PrintFigure("log C_D scale over 4000 seeds: sd", sd, "");
  EXPECT_NEAR(mean, 0.0, 4.0 * 0.3 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.3, 4.0 * 0.3 / std::sqrt(2.0 * n));
}

TEST(DispersedCdScale, ChangesTheTruthsDescentButNotTheParsedVehicle) {
  const Scenario dispersed = ParseScenario(ConfigReader::FromString(PaperText(), "paper.yaml"));
  ASSERT_EQ(dispersed.vehicle.cd_dispersion_log_sigma, 0.3);
  const Scenario nominal = ParseScenario(ConfigReader::FromString(
      Edited("cd_dispersion_log_sigma: 0.3", "cd_dispersion_log_sigma: 0.0"), "edited.yaml"));
  EXPECT_EQ(dispersed.vehicle.cd, nominal.vehicle.cd);
  const double scale = DispersedCdScale(dispersed);
  ASSERT_GT(std::abs(std::log(scale)), 0.01) << "this seed draws almost no dispersion: pick another";
  const TruthTrajectory a = SimulateScenario(nominal), b = SimulateScenario(dispersed);
  EXPECT_EQ(b.cd_scale(), scale);
  EXPECT_EQ(a.cd_scale(), 1.0);
  // More drag (in boost and in the descent alike), a slower impact, and
  // the other way round.
  const double va = a.Event("impact").state.velocity_ecef.norm(), vb = b.Event("impact").state.velocity_ecef.norm();
  if (scale > 1.0) {
    EXPECT_LT(vb, va);
  } else {
    EXPECT_GT(vb, va);
  }
  EXPECT_THAT(ParseError(Edited("cd_dispersion_log_sigma: 0.3", "cd_dispersion_log_sigma: -0.1")),
              HasSubstr("cd_dispersion_log_sigma"));
}

}  // namespace
}  // namespace irtrack::sim

namespace irtrack::sim {
namespace {

// paper.yaml's first `knowledge:` line replaced by `to`.
std::string WithFirstKnowledge(const std::string& to) {
  std::string text = PaperText();
  const std::string from = "knowledge: {pointing_sigma_urad: 0.0, position_sigma_m: 0.0}";
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "paper.yaml has no knowledge line";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(PoseKnowledge, ExactInThePaperScenarioAndKnownCamerasAreTheTrueOnes) {
  const Scenario& s = PaperScenario();
  ASSERT_EQ(s.satellites.size(), 2u);
  for (const SatelliteConfig& sat : s.satellites) EXPECT_TRUE(sat.knowledge.IsExact()) << sat.id;
  const std::vector<SatelliteCamera> known = KnownCameras(s, PaperCameras());
  ASSERT_EQ(known.size(), PaperCameras().size());
  for (size_t c = 0; c < known.size(); ++c) {
    EXPECT_EQ(known[c].cam_from_ecef, PaperCameras()[c].cam_from_ecef);
    EXPECT_EQ(known[c].position_ecef, PaperCameras()[c].position_ecef);
  }
}

TEST(PoseKnowledge, ParsedInMicroradiansAndCheckedByKey) {
  const Scenario s = ParseScenario(ConfigReader::FromString(
      WithFirstKnowledge("knowledge: {pointing_sigma_urad: 2.5, position_sigma_m: 40.0}"), "edited.yaml"));
  EXPECT_DOUBLE_EQ(s.satellites[0].knowledge.pointing_sigma_rad, 2.5e-6);
  EXPECT_EQ(s.satellites[0].knowledge.position_sigma_m, 40.0);
  EXPECT_TRUE(s.satellites[1].knowledge.IsExact());
  EXPECT_THAT(ParseError(WithFirstKnowledge("knowledge: {pointing_sigma_urad: -1.0}")),
              HasSubstr("pointing_sigma_urad"));
  EXPECT_THAT(ParseError(WithFirstKnowledge("knowledge: {pointing_sigma_urad: 1.0, bias_m: 3}")),
              HasSubstr("bias_m: unknown key"));
}

// Each seed draws a constant error per satellite and axis with the
// configured sigma; the same seed draws the same; a satellite with exact
// knowledge draws nothing.
TEST(PoseKnowledge, DrawsAreSeededPerSatelliteWithTheirSigmas) {
  Scenario s = PaperScenario();
  s.satellites[0].knowledge.pointing_sigma_rad = 3e-6;
  s.satellites[0].knowledge.position_sigma_m = 50.0;
  const PoseError first = DrawPoseError(s, 0);
  EXPECT_EQ(DrawPoseError(s, 0).rotation_rad, first.rotation_rad);
  EXPECT_EQ(DrawPoseError(s, 1).rotation_rad, Eigen::Vector3d::Zero());
  EXPECT_EQ(DrawPoseError(s, 1).position_m, Eigen::Vector3d::Zero());
  const int n = 3000;
  Eigen::Vector3d r2 = Eigen::Vector3d::Zero(), p2 = Eigen::Vector3d::Zero();
  double cross = 0.0;
  for (int k = 0; k < n; ++k) {
    s.seed = 777 + k;
    const PoseError e = DrawPoseError(s, 0);
    r2 += e.rotation_rad.cwiseAbs2();
    p2 += e.position_m.cwiseAbs2();
    cross += e.rotation_rad.x() / 3e-6 * e.position_m.x() / 50.0;
  }
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_NEAR(std::sqrt(r2[axis] / n), 3e-6, 4.0 * 3e-6 / std::sqrt(2.0 * n)) << "axis " << axis;
    EXPECT_NEAR(std::sqrt(p2[axis] / n), 50.0, 4.0 * 50.0 / std::sqrt(2.0 * n)) << "axis " << axis;
  }
  EXPECT_NEAR(cross / n, 0.0, 4.0 / std::sqrt(n)) << "rotation and position draws are independent";
}

// A tilt of the camera frame moves the image of a fixed direction by the
// focal length times the angle; a position error moves it by the
// cross-range offset over the range.
TEST(PoseKnowledge, WithPoseErrorMovesTheImageByTheAngle) {
  const SatelliteCamera& camera = PaperCameras()[0];
  const Eigen::Vector3d direction = camera.DirectionFromPixel(Eigen::Vector2d(700.0, 400.0));
  PoseError tilt;
  tilt.rotation_rad = Eigen::Vector3d(0.0, 4e-6, 0.0);
  const Eigen::Vector2d moved = *WithPoseError(camera, tilt).PixelFromDirection(direction);
  const Eigen::Vector2d shift = moved - Eigen::Vector2d(700.0, 400.0);
  PrintFigure("image shift of a 4 urad tilt about the camera y axis", shift.norm(), "px");
  EXPECT_NEAR(shift.norm(), camera.intrinsics[0] * 4e-6, 0.01 * camera.intrinsics[0] * 4e-6);
  EXPECT_GT(std::abs(shift.x()), 100.0 * std::abs(shift.y())) << "a y tilt moves the image along u";
  PoseError offset;
  offset.position_m = Eigen::Vector3d(0.0, 0.0, 1000.0);
  const SatelliteCamera shifted = WithPoseError(camera, offset);
  EXPECT_EQ(shifted.cam_from_ecef, camera.cam_from_ecef);
  EXPECT_EQ(shifted.position_ecef - camera.position_ecef, Eigen::Vector3d(0.0, 0.0, 1000.0));
}

}  // namespace
}  // namespace irtrack::sim
