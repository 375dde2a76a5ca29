// SPDX-License-Identifier: MIT
// Scenario files: every file in data/scenarios loads through the whole-file
// loader (unknown top-level keys rejected), paper.yaml is the paper's
// Table II, cross-field rules name their key, cameras are built as
// configured, and both paper cameras see the whole flight.
#include "sim/scenario.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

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

// Issue 25: Monte Carlo dispersions of the truth vehicle (thrust, burn
// time, kick angle, launch azimuth and pad), each a pure function of the
// seed and its own stream (DrawTruth).
namespace irtrack::sim {
namespace {

// `text` with `lines` inserted after the (unique) line that contains `anchor`.
std::string InsertAfterLine(std::string text, const std::string& anchor, const std::string& lines) {
  const size_t at = text.find(anchor);
  EXPECT_NE(at, std::string::npos) << "no line contains '" << anchor << "'";
  EXPECT_EQ(text.find(anchor, at + 1), std::string::npos) << "'" << anchor << "' is not unique";
  if (at == std::string::npos) return text;
  const size_t end = text.find('\n', at);
  text.insert(end + 1, lines);
  return text;
}

struct Dispersions {
  std::string thrust = "0.15", burn_time = "0.15", kick_deg = "15.0", azimuth_deg = "20.0",
              site_m = "50000.0";
};

// paper.yaml with the dispersion keys (the issue's values by default).
std::string DispersedText(const Dispersions& d = {}) {
  std::string text = PaperText();
  text = InsertAfterLine(text, "  azimuth_deg: 45.0", "  azimuth_dispersion_deg: " + d.azimuth_deg +
                                                          "\n  site_dispersion_m: " + d.site_m + "\n");
  text = InsertAfterLine(text, "  cd_dispersion_log_sigma: 0.3",
                         "  thrust_dispersion_fraction: " + d.thrust +
                             "\n  burn_time_dispersion_fraction: " + d.burn_time + "\n");
  text = InsertAfterLine(text, "  kick_angle_deg: 40.0", "  kick_angle_dispersion_deg: " + d.kick_deg + "\n");
  return text;
}

Scenario Parsed(const std::string& text) { return ParseScenario(ConfigReader::FromString(text, "edited.yaml")); }

TEST(DrawTruth, PaperYamlHasNoFlightDispersionAndDarkBodyHasTheIssuesValues) {
  // paper.yaml's results must not change: it disperses the C_D only.
  const Scenario& paper = PaperScenario();
  EXPECT_EQ(paper.vehicle.thrust_dispersion_fraction, 0.0);
  EXPECT_EQ(paper.vehicle.burn_time_dispersion_fraction, 0.0);
  EXPECT_EQ(paper.pitch_program.kick_angle_dispersion_rad, 0.0);
  EXPECT_EQ(paper.launch.azimuth_dispersion_rad, 0.0);
  EXPECT_EQ(paper.launch.site_dispersion_m, 0.0);
  EXPECT_FALSE(PaperTruth().draws().HasFlightDispersion());
  const Scenario dark = ParseScenario(ConfigReader::FromFile(testutil::DataPath("scenarios/paper_dark_body.yaml")));
  EXPECT_EQ(dark.vehicle.thrust_dispersion_fraction, 0.15);
  EXPECT_EQ(dark.vehicle.burn_time_dispersion_fraction, 0.15);
  EXPECT_DOUBLE_EQ(RadToDeg(dark.pitch_program.kick_angle_dispersion_rad), 15.0);
  EXPECT_DOUBLE_EQ(RadToDeg(dark.pitch_program.kick_angle_rad), 40.0);  // 25-55 deg
  EXPECT_GT(dark.launch.azimuth_dispersion_rad, 0.0);
  EXPECT_GT(dark.launch.site_dispersion_m, 0.0);
}

// 0 (or absent) draws nothing: the truth is the nominal vehicle, bit for bit.
TEST(DrawTruth, ZeroDispersionFliesExactlyTheNominalVehicle) {
  const Scenario& absent = PaperScenario();
  const Scenario zero = Parsed(DispersedText({"0", "0.0", "0", "0.0", "0"}));
  for (const Scenario* s : {&absent, &zero}) {
    const TruthDraws d = DrawTruth(*s);
    EXPECT_EQ(d.cd_scale, DispersedCdScale(*s));
    EXPECT_EQ(d.thrust_scale, 1.0);
    EXPECT_EQ(d.burn_time_scale, 1.0);
    EXPECT_EQ(d.kick_angle_offset_rad, 0.0);
    EXPECT_EQ(d.azimuth_offset_rad, 0.0);
    EXPECT_EQ(d.site_offset_en_m, Eigen::Vector2d::Zero());
    EXPECT_FALSE(d.HasFlightDispersion());
    EXPECT_EQ(TruthVehicle(*s).thrust_vac_n, s->vehicle.thrust_vac_n);
    EXPECT_EQ(TruthVehicle(*s).burn_time_s, s->vehicle.burn_time_s);
    EXPECT_EQ(TruthVehicle(*s).propellant_mass_kg, s->vehicle.propellant_mass_kg);
    const PitchProgram p = TruthPitchProgram(*s);
    EXPECT_EQ(p.kick_angle_rad, s->pitch_program.kick_angle_rad);
    EXPECT_EQ(p.cutoff_time_s, s->pitch_program.cutoff_time_s);
    const LaunchSite site = TruthLaunchSite(*s);
    EXPECT_EQ(site.azimuth_rad, s->launch.azimuth_rad);
    EXPECT_EQ(site.geodetic.latitude_rad, s->launch.geodetic.latitude_rad);
    EXPECT_EQ(site.geodetic.longitude_rad, s->launch.geodetic.longitude_rad);
    EXPECT_EQ(site.geodetic.height_m, s->launch.geodetic.height_m);
  }
  // The explicit zeros fly the same samples as the file without the keys.
  const TruthTrajectory truth = SimulateScenario(zero);
  ASSERT_EQ(truth.samples().size(), PaperTruth().samples().size());
  for (size_t i = 0; i < truth.samples().size(); ++i) {
    ASSERT_EQ(truth.samples()[i].t_s, PaperTruth().samples()[i].t_s) << i;
    ASSERT_EQ(truth.samples()[i].position_ecef, PaperTruth().samples()[i].position_ecef) << i;
    ASSERT_EQ(truth.samples()[i].velocity_ecef, PaperTruth().samples()[i].velocity_ecef) << i;
  }
}

TEST(DrawTruth, DeterministicPerSeedAndDifferentBetweenSeeds) {
  Scenario s = Parsed(DispersedText());
  const TruthDraws a = DrawTruth(s), again = DrawTruth(s);
  EXPECT_EQ(a.thrust_scale, again.thrust_scale);
  EXPECT_EQ(a.burn_time_scale, again.burn_time_scale);
  EXPECT_EQ(a.kick_angle_rad, again.kick_angle_rad);
  EXPECT_EQ(a.azimuth_rad, again.azimuth_rad);
  EXPECT_EQ(a.site_offset_en_m, again.site_offset_en_m);
  EXPECT_TRUE(a.HasFlightDispersion());
  const TruthTrajectory first = SimulateScenario(s);
  EXPECT_EQ(SimulateScenario(s).Event("impact").state.position_ecef, first.Event("impact").state.position_ecef);
  // The truth carries what was drawn.
  EXPECT_EQ(first.draws().thrust_scale, a.thrust_scale);
  EXPECT_EQ(first.draws().burn_time_scale, a.burn_time_scale);
  EXPECT_EQ(first.draws().kick_angle_rad, a.kick_angle_rad);
  EXPECT_EQ(first.draws().azimuth_rad, a.azimuth_rad);
  EXPECT_EQ(first.draws().launch_site.latitude_rad, a.launch_site.latitude_rad);
  EXPECT_EQ(first.cd_scale(), a.cd_scale);
  EXPECT_EQ(GeodeticFromEcef(first.Event("launch").state.position_ecef).longitude_rad,
            GeodeticFromEcef(EcefFromGeodetic(a.launch_site)).longitude_rad);
  // Every draw differs between seeds (50 seeds, as a campaign of 50 runs).
  std::set<double> thrust, burn, kick, azimuth, east;
  for (int k = 0; k < 50; ++k) {
    s.seed = 5000 + 7 * k;
    const TruthDraws d = DrawTruth(s);
    thrust.insert(d.thrust_scale);
    burn.insert(d.burn_time_scale);
    kick.insert(d.kick_angle_rad);
    azimuth.insert(d.azimuth_rad);
    east.insert(d.site_offset_en_m.x());
  }
  for (const auto* set : {&thrust, &burn, &kick, &azimuth, &east}) EXPECT_EQ(set->size(), 50u);
  const TruthTrajectory other = SimulateScenario(s);
  EXPECT_GT((other.Event("impact").state.position_ecef - first.Event("impact").state.position_ecef).norm(), 1e3);
}

// Over many seeds each draw is uniform in its range: inside the bounds,
// the mean at the nominal, the spread of a uniform, the extremes near the
// bounds; the draws are mutually uncorrelated (own streams).
TEST(DrawTruth, EachDrawIsUniformInItsRange) {
  Scenario s = Parsed(DispersedText());
  const int n = 4000;
  const double f = 0.15, kick_rad = DegToRad(15.0), az_rad = DegToRad(20.0), radius_m = 50e3;
  struct Stats {
    double sum = 0.0, sum2 = 0.0, min = 1e300, max = -1e300;
    void Add(double x) {
      sum += x;
      sum2 += x * x;
      min = std::min(min, x);
      max = std::max(max, x);
    }
  };
  // Each in units of its half-width, about its nominal: U(-1, 1).
  Stats thrust, burn, kick, azimuth;
  double r2 = 0.0, max_r = 0.0, cross = 0.0, east_sum = 0.0, north_sum = 0.0;
  int inner = 0;
  for (int k = 0; k < n; ++k) {
    s.seed = 100000 + k;
    const TruthDraws d = DrawTruth(s);
    thrust.Add((d.thrust_scale - 1.0) / f);
    burn.Add((d.burn_time_scale - 1.0) / f);
    kick.Add((d.kick_angle_rad - s.pitch_program.kick_angle_rad) / kick_rad);
    azimuth.Add((d.azimuth_rad - s.launch.azimuth_rad) / az_rad);
    cross += (d.thrust_scale - 1.0) / f * (d.burn_time_scale - 1.0) / f;
    const double rho = d.site_offset_en_m.norm();
    r2 += rho * rho;
    max_r = std::max(max_r, rho);
    inner += rho < 0.5 * radius_m ? 1 : 0;
    east_sum += d.site_offset_en_m.x();
    north_sum += d.site_offset_en_m.y();
    if (k < 100) {
      // The pad is on the ground (height unchanged), rho from the nominal
      // one on the tangent plane: along the ground R atan(rho / R) ~ rho -
      // rho^3 / (3 R^2) (1.0 m at 50 km; the radius of curvature varies by
      // 0.5 % with the direction here, 5 mm of it).
      EXPECT_EQ(d.launch_site.height_m, s.launch.geodetic.height_m);
      constexpr double kEarthRadiusM = 6371e3;
      EXPECT_NEAR(GeodesicInverse(s.launch.geodetic, d.launch_site).distance_m,
                  rho - rho * rho * rho / (3.0 * kEarthRadiusM * kEarthRadiusM), 0.02);
      EXPECT_EQ(TruthLaunchSite(s).geodetic.latitude_rad, d.launch_site.latitude_rad);
    }
  }
  // U(-1, 1): mean 0 and sd 1/sqrt(3); tolerances 4 standard errors (the sd
  // of x^2 for U(-1, 1) is 2/sqrt(45)); with 4000 draws the extremes are
  // within ~1e-3 of the bounds.
  for (const Stats* st : {&thrust, &burn, &kick, &azimuth}) {
    const double mean = st->sum / n, sd = std::sqrt(st->sum2 / n - mean * mean);
    EXPECT_NEAR(mean, 0.0, 4.0 / std::sqrt(3.0 * n));
    EXPECT_NEAR(sd * sd, 1.0 / 3.0, 4.0 * 2.0 / std::sqrt(45.0 * n));
    EXPECT_GE(st->min, -1.0);
    EXPECT_LE(st->max, 1.0);
    EXPECT_LT(st->min, -0.99);
    EXPECT_GT(st->max, 0.99);
  }
  PrintFigure("thrust scale over 4000 seeds: min", 1.0 + f * thrust.min, "");
  PrintFigure("thrust scale over 4000 seeds: max", 1.0 + f * thrust.max, "");
  PrintFigure("kick angle over 4000 seeds: min", RadToDeg(s.pitch_program.kick_angle_rad + kick_rad * kick.min), "deg");
  PrintFigure("kick angle over 4000 seeds: max", RadToDeg(s.pitch_program.kick_angle_rad + kick_rad * kick.max), "deg");
  EXPECT_NEAR(cross / n, 0.0, 4.0 / 3.0 / std::sqrt(n)) << "thrust and burn time draws are independent";
  // Uniform in the disc: E[rho^2] = R^2 / 2 (sd of rho^2 / R^2: 1/sqrt(12)),
  // a quarter inside R/2, centred on the nominal pad.
  EXPECT_LE(max_r, radius_m);
  EXPECT_GT(max_r, 0.995 * radius_m);
  EXPECT_NEAR(r2 / n / (radius_m * radius_m), 0.5, 4.0 / std::sqrt(12.0 * n));
  EXPECT_NEAR(static_cast<double>(inner) / n, 0.25, 4.0 * std::sqrt(0.25 * 0.75 / n));
  EXPECT_NEAR(east_sum / n, 0.0, 4.0 * radius_m / 2.0 / std::sqrt(n));
  EXPECT_NEAR(north_sum / n, 0.0, 4.0 * radius_m / 2.0 / std::sqrt(n));
}

// The burn time scales with the same propellant (the mass flow changes);
// the cut-off follows it: the default (burn-out) and a commanded one alike.
TEST(DrawTruth, ThrustAndBurnTimeScaleTheVehicleAndTheCutoff) {
  Scenario s = Parsed(DispersedText());
  const TruthDraws d = DrawTruth(s);
  ASSERT_GT(std::abs(d.burn_time_scale - 1.0), 0.01) << "this seed draws almost no dispersion: pick another";
  const VehicleConfig v = TruthVehicle(s);
  EXPECT_EQ(v.thrust_vac_n, s.vehicle.thrust_vac_n * d.thrust_scale);
  EXPECT_EQ(v.burn_time_s, s.vehicle.burn_time_s * d.burn_time_scale);
  EXPECT_EQ(v.propellant_mass_kg, s.vehicle.propellant_mass_kg);
  EXPECT_EQ(v.launch_mass_kg, s.vehicle.launch_mass_kg);
  EXPECT_DOUBLE_EQ(v.MassFlow(), s.vehicle.MassFlow() / d.burn_time_scale);
  EXPECT_EQ(TruthPitchProgram(s).cutoff_time_s, v.burn_time_s);
  const TruthTrajectory truth = SimulateScenario(s);
  EXPECT_EQ(truth.BurnoutTime(), v.burn_time_s);
  EXPECT_NEAR(truth.Event("burnout").state.mass_kg, s.vehicle.DryMass(), 1e-6);  // all propellant burnt
  // Thrust at lift-off: T_vac - p0 A_exit.
  EXPECT_NEAR(truth.samples().front().thrust_n, v.thrust_vac_n - 101325.0 * v.nozzle_exit_area_m2, 1.0);
  // A commanded cut-off keeps its share of the burn.
  const Scenario commanded = Parsed(InsertAfterLine(DispersedText(), "  kick_angle_deg: 40.0", "  cutoff_time_s: 60.0\n"));
  EXPECT_EQ(commanded.pitch_program.cutoff_time_s, 60.0);
  EXPECT_DOUBLE_EQ(TruthPitchProgram(commanded).cutoff_time_s, 60.0 * d.burn_time_scale);
  EXPECT_DOUBLE_EQ(SimulateScenario(commanded).BurnoutTime(), 60.0 * d.burn_time_scale);
}

TEST(ParseScenario, DispersionKeysAreRangeCheckedByKey) {
  struct Case {
    Dispersions d;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{.thrust = "-0.1"}, "vehicle.thrust_dispersion_fraction: must be in [0, 0.5], got -0.1"},
      {{.thrust = "0.6"}, "vehicle.thrust_dispersion_fraction: must be in [0, 0.5], got 0.6"},
      {{.thrust = ".nan"}, "vehicle.thrust_dispersion_fraction: must be in"},
      {{.burn_time = "-0.01"}, "vehicle.burn_time_dispersion_fraction: must be in [0, 0.5]"},
      {{.burn_time = "0.51"}, "vehicle.burn_time_dispersion_fraction: must be in [0, 0.5]"},
      {{.burn_time = ".nan"}, "vehicle.burn_time_dispersion_fraction: must be in"},
      {{.kick_deg = "-1"}, "pitch_program.kick_angle_dispersion_deg: must be in [0, 30]"},
      {{.kick_deg = "31"}, "pitch_program.kick_angle_dispersion_deg: must be in [0, 30]"},
      {{.kick_deg = ".nan"}, "pitch_program.kick_angle_dispersion_deg: must be in"},
      {{.azimuth_deg = "-5"}, "launch.azimuth_dispersion_deg: must be in [0, 180]"},
      {{.azimuth_deg = "181"}, "launch.azimuth_dispersion_deg: must be in [0, 180]"},
      {{.azimuth_deg = ".nan"}, "launch.azimuth_dispersion_deg: must be in"},
      {{.site_m = "-1"}, "launch.site_dispersion_m: must be in [0, 500000]"},
      {{.site_m = "600000"}, "launch.site_dispersion_m: must be in [0, 500000]"},
      {{.site_m = ".nan"}, "launch.site_dispersion_m: must be in"},
      {{.site_m = "far"}, "launch.site_dispersion_m: must be a number, got 'far'"},
  };
  for (const Case& c : cases) {
    const std::string error = ParseError(DispersedText(c.d));
    EXPECT_THAT(error, HasSubstr("edited.yaml:"));
    EXPECT_THAT(error, HasSubstr(c.message));
  }
  // The limits themselves are accepted.
  EXPECT_NO_THROW(Parsed(DispersedText({"0.5", "0.5", "30", "180", "500000"})));
  // The dispersed kick angle must stay in (0, 90) deg: 40 +- 30 does, 40 +-
  // 15 around 10 or 80 does not.
  EXPECT_NO_THROW(Parsed(DispersedText({.kick_deg = "30"})));
  EXPECT_THAT(ParseError(Edited("kick_angle_deg: 40.0", "kick_angle_deg: 10.0\n  kick_angle_dispersion_deg: 15.0")),
              HasSubstr("pitch_program.kick_angle_dispersion_deg: = 15 would draw kick angles in [-5, 25] deg: "
                        "kick_angle_deg +- it must stay inside (0, 90) deg"));
  EXPECT_THAT(ParseError(Edited("kick_angle_deg: 40.0", "kick_angle_deg: 80.0\n  kick_angle_dispersion_deg: 10.0")),
              HasSubstr("pitch_program.kick_angle_dispersion_deg: = 10 would draw kick angles in [70, 90] deg"));
  // Vertical rise + kick (8 + 60 s) must end before the shortest cut-off:
  // 80 x (1 - 0.15) = 68 s does, 80 x (1 - 0.2) = 64 s does not.
  const std::string long_kick = "kick_duration_s: 60.0";
  EXPECT_NO_THROW(Parsed(Edited("kick_duration_s: 12.0", long_kick)));
  std::string text = DispersedText();
  text.replace(text.find("kick_duration_s: 12.0"), 21, long_kick);
  EXPECT_NO_THROW(Parsed(text));
  text.replace(text.find("burn_time_dispersion_fraction: 0.15"), 35, "burn_time_dispersion_fraction: 0.2");
  EXPECT_THAT(ParseError(text), HasSubstr("pitch_program.kick_duration_s: vertical rise + kick must end before the "
                                          "shortest dispersed cut-off (64 s"));
  // Unknown keys are still rejected, in each section.
  EXPECT_THAT(ParseError(InsertAfterLine(DispersedText(), "  azimuth_deg: 45.0", "  azimuth_dispersion: 5.0\n")),
              HasSubstr("launch.azimuth_dispersion: unknown key"));
  EXPECT_THAT(ParseError(InsertAfterLine(DispersedText(), "  kick_angle_deg: 40.0", "  kick_dispersion_deg: 5.0\n")),
              HasSubstr("pitch_program.kick_dispersion_deg: unknown key"));
  EXPECT_THAT(ParseError(InsertAfterLine(DispersedText(), "  cd_dispersion_log_sigma: 0.3", "  thrust_dispersion: 0.1\n")),
              HasSubstr("vehicle.thrust_dispersion: unknown key"));
}

}  // namespace
}  // namespace irtrack::sim
