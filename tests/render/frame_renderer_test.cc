// SPDX-License-Identifier: MIT
#include "render/frame_renderer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/config_reader.h"
#include "render/atmosphere_transmission.h"
#include "sim/earth.h"
#include "sim/satellite_camera.h"
#include "tests/testutil/testutil.h"
#include "tests/render/render_testing.h"

namespace irtrack::render {
namespace {

using rendertest::Paper;
using rendertest::WindowAround;
using rendertest::WithoutAtmosphere;
using rendertest::WithoutPatterns;

struct Moments {
  double sum = 0.0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
};

// Sum and intensity centroid of an image (pixel (i, j) at u = x0 + i, v = y0 + j).
template <typename T>
Moments ImageMoments(const cv::Mat_<T>& image, double offset, int x0 = 0, int y0 = 0) {
  Moments m;
  for (int j = 0; j < image.rows; ++j) {
    for (int i = 0; i < image.cols; ++i) {
      const double e = static_cast<double>(image(j, i)) - offset;
      m.sum += e;
      m.centroid += e * Eigen::Vector2d(x0 + i, y0 + j);
    }
  }
  m.centroid /= m.sum;
  return m;
}

// The frame of `camera` whose time tag is nearest t_s.
long long FrameNear(const rendertest::Reference& ref, size_t camera, double t_s) {
  const sim::SatelliteCamera& c = ref.cameras.at(camera);
  return std::llround((t_s - c.first_frame_s) * c.frame_rate_hz);
}

// The time in boost at which the body is at ellipsoid height h (bisection:
// the height rises monotonically until cut-off).
double BoostTimeAtHeight(const rendertest::Reference& ref, double height_m) {
  double lo = ref.truth.StartTime(), hi = ref.truth.BurnoutTime();
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (sim::EllipsoidHeight(ref.truth.PositionAt(mid)) < height_m ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// A noiseless render of the midcourse point target over a 5 x 5 grid of
// subpixel positions: the intensity centroid is at the truth centroid
// within 0.01 px (this pins the pixel convention) and the total signal is
// signal_e within 0.5 %; once for the expected electrons, once for the
// counts of a full noiseless render (gain 1 e-/DN, no background).
TEST(FrameRenderer, NoiselessPointTargetCentroidAndFluxOverSubpixelGrid) {
  const rendertest::Reference& ref = Paper();
  const long long frame = rendertest::MidcourseFrame(ref);
  std::vector<sim::SatelliteCamera> cameras;
  for (int a = 0; a < 5; ++a) {
    for (int b = 0; b < 5; ++b) {
      cameras.push_back(WindowAround(ref, 0, frame, 48, 48, 0.2 * a, 0.2 * b));
      cameras.back().id = "grid" + std::to_string(cameras.size());
    }
  }
  RenderConfig config = WithoutPatterns(ref.config);
  config.sampling.noise = false;
  config.background.earth_radiance_w_per_m2_sr = 0.0;
  config.detector.dark_current_e_per_s = 0.0;
  config.detector.gain_e_per_dn = 1.0;
  config.detector.bias_dn = 100.0;
  config.detector.adc_bits = 16;
  config.detector.full_well_e = 1e7;
  const FrameRenderer renderer(config, ref.scenario, ref.truth, cameras);
  double worst_centroid = 0.0, worst_flux = 0.0;
  for (size_t c = 0; c < cameras.size(); ++c) {
    const FrameTruth truth = renderer.Truth(c, frame);
    ASSERT_TRUE(truth.drawn);
    ASSERT_EQ(truth.phase, sim::Phase::kMidcourse);
    // The window put the body at (24 + du, 24 + dv).
    EXPECT_NEAR(truth.body_px.x(), 24.0 + 0.2 * (c / 5), 1e-6);
    EXPECT_NEAR(truth.body_px.y(), 24.0 + 0.2 * (c % 5), 1e-6);
    // Symmetric smear of a point in near-uniform motion: the centroid is the
    // mid-exposure position.
    EXPECT_LT((truth.centroid_px - truth.body_px).norm(), 1e-3);

    const TargetStamp stamp = renderer.ExpectedTarget(c, frame);
    const Moments expected = ImageMoments(stamp.electrons, 0.0, stamp.x0, stamp.y0);
    EXPECT_LT((expected.centroid - truth.centroid_px).norm(), 0.01);
    EXPECT_NEAR(expected.sum / truth.signal_e, 1.0, 0.005);

    const Frame rendered = renderer.Render(c, frame);
    const Moments counts = ImageMoments(rendered.pixels, config.detector.bias_dn);
    EXPECT_LT((counts.centroid - truth.centroid_px).norm(), 0.01) << c;
    EXPECT_NEAR(counts.sum / truth.signal_e, 1.0, 0.005) << c;
    worst_centroid = std::max(worst_centroid, (counts.centroid - truth.centroid_px).norm());
    worst_flux = std::max(worst_flux, std::abs(counts.sum / truth.signal_e - 1.0));
  }
  RecordProperty("worst_centroid_error_px", std::to_string(worst_centroid));
  RecordProperty("worst_flux_error", std::to_string(worst_flux));
  std::printf("noiseless render: worst centroid error %.2e px, worst flux error %.2e\n",
              worst_centroid, worst_flux);
}

// During boost the blob trails the body along -velocity: the truth centroid
// is behind the body (against the apparent motion) and the rendered
// intensity centroid sits on it. Without the atmosphere (at this frame, 48 s
// and ~17 km, it still absorbs most of the plume; Issue25* below).
TEST(FrameRenderer, BoostPlumeTrailsTheBody) {
  const rendertest::Reference& ref = Paper();
  const long long frame = rendertest::BoostFrame(ref);
  RenderConfig config = WithoutAtmosphere(WithoutPatterns(ref.config));
  const std::vector<sim::SatelliteCamera> cameras = {WindowAround(ref, 0, frame, 64, 64, 0.3, 0.6)};
  const FrameRenderer renderer(config, ref.scenario, ref.truth, cameras);
  const FrameTruth truth = renderer.Truth(0, frame);
  ASSERT_EQ(truth.phase, sim::Phase::kBoost);
  EXPECT_GT(truth.intensity.plume_w_per_sr, 0.0);
  const Eigen::Vector2d motion = renderer.Truth(0, frame + 1).body_px - renderer.Truth(0, frame - 1).body_px;
  const Eigen::Vector2d trail = truth.centroid_px - truth.body_px;
  EXPECT_GT(trail.norm(), 0.3);
  EXPECT_LT(trail.dot(motion), 0.0);
  const TargetStamp stamp = renderer.ExpectedTarget(0, frame);
  const Moments m = ImageMoments(stamp.electrons, 0.0, stamp.x0, stamp.y0);
  EXPECT_LT((m.centroid - truth.centroid_px).norm(), 0.01);
  EXPECT_NEAR(m.sum / truth.signal_e, 1.0, 0.005);
  // The plume saturates the sensor.
  EXPECT_GT(truth.peak_e + truth.background_e, config.detector.full_well_e);
  const Frame rendered = renderer.Render(0, frame);
  double max_dn = 0.0;
  cv::minMaxLoc(rendered.pixels, nullptr, &max_dn);
  EXPECT_EQ(max_dn, std::floor(config.detector.full_well_e / config.detector.gain_e_per_dn +
                               config.detector.bias_dn + 0.5));
}

// The measured variance of a flat field equals shot + read + quantization
// within 3 %: on the Gaussian path (~16,500 e-) and on the exact Poisson
// path (~250 e-).
TEST(FrameRenderer, FlatFieldVarianceMatchesTheNoiseModel) {
  const rendertest::Reference& ref = Paper();
  for (double radiance_scale : {1.0, 0.01}) {
    RenderConfig config = WithoutPatterns(ref.config);
    config.background.earth_radiance_w_per_m2_sr *= radiance_scale;
    const std::vector<sim::SatelliteCamera> cameras = {ref.cameras[0]};
    const FrameRenderer renderer(config, ref.scenario, ref.truth, cameras);
    const long long frame = 0;  // before the light of the launch arrives: no target
    ASSERT_FALSE(renderer.Truth(0, frame).drawn);
    const Frame f = renderer.Render(0, frame);
    cv::Scalar mean, stddev;
    cv::meanStdDev(f.pixels, mean, stddev);
    const DetectorConfig& d = config.detector;
    const double m = renderer.NominalSkyElectrons(0) + renderer.DarkElectrons();
    const double expected =
        (m + d.read_noise_e * d.read_noise_e) / (d.gain_e_per_dn * d.gain_e_per_dn) + 1.0 / 12.0;
    const double measured = stddev[0] * stddev[0];
    EXPECT_NEAR(measured / expected, 1.0, 0.03) << "mean " << m << " e-";
    EXPECT_NEAR(mean[0], d.bias_dn + m / d.gain_e_per_dn, 0.02);
    std::printf("flat field at %.0f e-: variance %.4f DN^2, model %.4f DN^2 (ratio %.4f)\n", m, measured,
                expected, measured / expected);
  }
}

// Fixed patterns are the same in every frame of a camera and differ between
// cameras (noise off, clutter off so that nothing else changes).
TEST(FrameRenderer, FixedPatternsSameInEveryFrameDifferentBetweenCameras) {
  const rendertest::Reference& ref = Paper();
  RenderConfig config = ref.config;
  config.sampling.noise = false;
  config.background.clutter_rms_fraction = 0.0;
  const FrameRenderer renderer(config, ref.scenario, ref.truth, ref.cameras);
  const Frame a0 = renderer.Render(0, 0);
  const Frame a1 = renderer.Render(0, 1);
  const Frame b0 = renderer.Render(1, 0);
  ASSERT_FALSE(renderer.Truth(0, 1).drawn);
  EXPECT_EQ(cv::countNonZero(a0.pixels != a1.pixels), 0);
  EXPECT_GT(cv::countNonZero(a0.pixels != b0.pixels), static_cast<int>(a0.pixels.total() / 10));
  // Hot pixels stand out by hot_pixel_dark_current * t_int / gain, dead
  // pixels read bias + offset.
  const FixedPattern& fp = renderer.fixed_pattern(0);
  const double background_dn = (renderer.NominalSkyElectrons(0) + renderer.DarkElectrons()) /
                               config.detector.gain_e_per_dn;
  const double hot_dn =
      config.detector.hot_pixel_dark_current_e_per_s * config.detector.integration_time_s /
      config.detector.gain_e_per_dn;
  for (const Defect& d : fp.defects) {
    const double dn = a0.pixels(d.y, d.x) - config.detector.bias_dn;
    if (d.dead) {
      EXPECT_NEAR(dn, fp.OffsetDn(d.x, d.y), 0.51);
    } else {
      EXPECT_NEAR(dn, background_dn + hot_dn, 0.1 * background_dn);
    }
  }
}

TEST(FrameRenderer, SameBytesTwiceInAnyOrderAndAnotherSeedDiffers) {
  const rendertest::Reference& ref = Paper();
  const long long frame = rendertest::MidcourseFrame(ref);
  const FrameRenderer a(ref.config, ref.scenario, ref.truth, ref.cameras);
  const FrameRenderer b(ref.config, ref.scenario, ref.truth, ref.cameras);
  const Frame a1 = a.Render(1, frame + 1);
  const Frame a0 = a.Render(1, frame);
  const Frame b0 = b.Render(1, frame);
  const Frame b1 = b.Render(1, frame + 1);
  EXPECT_EQ(cv::countNonZero(a0.pixels != b0.pixels), 0);
  EXPECT_EQ(cv::countNonZero(a1.pixels != b1.pixels), 0);
  // Consecutive frames have independent noise.
  EXPECT_GT(cv::countNonZero(a0.pixels != a1.pixels), static_cast<int>(a0.pixels.total() / 2));
  sim::Scenario other = ref.scenario;
  other.seed += 1;
  const FrameRenderer c(ref.config, other, ref.truth, ref.cameras);
  const Frame c0 = c.Render(1, frame);
  // Independent noise of ~3.3 DN rms: ~9 % of the pixels agree by chance.
  EXPECT_GT(cv::countNonZero(a0.pixels != c0.pixels), static_cast<int>(0.8 * a0.pixels.total()));
}

// The truth's body position is the simulator's apparent track point (one
// line-of-sight function for everything).
TEST(FrameRenderer, TruthUsesTheApparentLineOfSight) {
  const rendertest::Reference& ref = Paper();
  const FrameRenderer renderer(ref.config, ref.scenario, ref.truth, ref.cameras);
  for (long long frame : {0LL, 2LL, 300LL, 3000LL, 6000LL}) {
    for (size_t c = 0; c < 2; ++c) {
      const sim::TrackPoint p = sim::ApparentTrackPoint(ref.cameras[c], ref.truth, frame,
                                                        ref.scenario.line_of_sight, ref.scenario.earth_margin_m);
      const FrameTruth t = renderer.Truth(c, frame);
      EXPECT_EQ(t.body_px, p.pixel);
      EXPECT_EQ(t.visible, p.visible);
      EXPECT_EQ(t.in_fov, p.in_fov);
      EXPECT_EQ(t.t_s, ref.cameras[c].FrameTime(frame));
      if (t.visible) {
        EXPECT_TRUE(t.drawn);
        EXPECT_GT(t.signal_e, 0.0);
      }
    }
  }
}

// The reference scenario's design point: the midcourse body has a modest
// peak-pixel SNR (15-40 was the aim) and the terminal phase brightens.
TEST(FrameRenderer, ReferenceScenarioSignalLevels) {
  const rendertest::Reference& ref = Paper();
  const FrameRenderer renderer(ref.config, ref.scenario, ref.truth, ref.cameras);
  const double t_bo = ref.truth.BurnoutTime();
  const double t_term = ref.truth.Event("terminal").state.t_s;
  double snr_min = 1e9, snr_max = 0.0;
  for (int i = 1; i < 20; ++i) {
    const double t = t_bo + 10.0 + (t_term - t_bo - 20.0) * i / 20.0;
    const long long frame = std::llround(t * ref.cameras[0].frame_rate_hz);
    const FrameTruth truth = renderer.Truth(0, frame);
    ASSERT_EQ(truth.phase, sim::Phase::kMidcourse);
    snr_min = std::min(snr_min, truth.peak_snr);
    snr_max = std::max(snr_max, truth.peak_snr);
  }
  std::printf("midcourse peak SNR of the body: %.1f to %.1f\n", snr_min, snr_max);
  EXPECT_GT(snr_min, 12.0);
  EXPECT_LT(snr_max, 40.0);
  const FrameTruth terminal = renderer.Truth(0, rendertest::TerminalFrame(ref));
  EXPECT_EQ(terminal.phase, sim::Phase::kTerminal);
  EXPECT_GT(terminal.intensity.heating_w_per_sr, terminal.intensity.body_w_per_sr);
}

// The noiseless render is the quantized expected image.
TEST(FrameRenderer, NoiselessRenderIsTheQuantizedExpectation) {
  const rendertest::Reference& ref = Paper();
  RenderConfig config = ref.config;
  config.sampling.noise = false;
  const long long frame = rendertest::BoostFrame(ref);
  const std::vector<sim::SatelliteCamera> cameras = {WindowAround(ref, 1, frame, 96, 80, 0.1, 0.9)};
  const FrameRenderer renderer(config, ref.scenario, ref.truth, cameras);
  const cv::Mat1f mean = renderer.ExpectedElectrons(0, frame);
  const Frame f = renderer.Render(0, frame);
  const FixedPattern& fp = renderer.fixed_pattern(0);
  const DetectorConfig& d = config.detector;
  for (int y = 0; y < mean.rows; ++y) {
    for (int x = 0; x < mean.cols; ++x) {
      const double e = std::min<double>(mean(y, x), d.full_well_e);
      const double dn = std::min<double>(std::floor(e / d.gain_e_per_dn + d.bias_dn + fp.OffsetDn(x, y) + 0.5),
                                         d.AdcMaxDn());
      ASSERT_NEAR(f.pixels(y, x), dn, 1.0) << x << "," << y;  // float vs double rounding at .5
    }
  }
}

// A camera that sees the Earth's limb: the pixels beyond it get dark current
// only (space is black), in one run per row.
TEST(FrameRenderer, SpaceBeyondTheLimbIsDark) {
  const rendertest::Reference& ref = Paper();
  sim::SatelliteCamera cam = ref.cameras[0];
  cam.width_px = 160;
  cam.height_px = 120;
  cam.intrinsics = {cam.intrinsics[0] / 8, cam.intrinsics[1] / 8, 79.5, 59.5};  // 16 x 12.8 deg
  // Boresight at the limb: the Earth's angular radius seen from the satellite.
  const Eigen::Vector3d nadir = -cam.position_ecef.normalized();
  const double radius = std::asin(sim::kWgs84A / cam.position_ecef.norm());
  const Eigen::Vector3d east = Eigen::Vector3d::UnitZ().cross(nadir).normalized();
  const Eigen::Vector3d boresight = std::cos(radius) * nadir + std::sin(radius) * east;
  cam.cam_from_ecef = sim::CamFromEcefLookAt(boresight, Eigen::Vector3d::UnitZ());
  RenderConfig config = WithoutPatterns(ref.config);
  const FrameRenderer renderer(config, ref.scenario, ref.truth, {cam});
  const cv::Mat1f mean = renderer.ExpectedElectrons(0, 0, false);
  const float dark = static_cast<float>(renderer.DarkElectrons());
  const int dark_pixels = cv::countNonZero(mean == dark);
  EXPECT_GT(dark_pixels, static_cast<int>(0.2 * mean.total()));
  EXPECT_LT(dark_pixels, static_cast<int>(0.8 * mean.total()));
  for (int y = 0; y < mean.rows; ++y) {
    int runs = 0;
    for (int x = 0; x < mean.cols; ++x) {
      if (mean(y, x) > dark && (x == 0 || mean(y, x - 1) == dark)) ++runs;
    }
    EXPECT_LE(runs, 1) << "row " << y;
  }
}

// Motion smear: sub-sampling the exposure spreads a point along its apparent
// motion by the variance of a uniform smear, (motion during t_int)^2 / 12.
TEST(FrameRenderer, ExposureSmearSpreadsAlongTheMotion) {
  const rendertest::Reference& ref = Paper();
  const long long frame = rendertest::TerminalFrame(ref);
  RenderConfig config = WithoutPatterns(ref.config);
  config.target.reentry_heating_m2_per_sr = 0.0;
  config.detector.integration_time_s = 0.1;
  auto second_moments = [&](int samples, Eigen::Vector2d* motion) {
    config.sampling.exposure_samples = samples;
    const std::vector<sim::SatelliteCamera> cameras = {WindowAround(ref, 0, frame, 48, 48, 0.4, 0.4)};
    const FrameRenderer renderer(config, ref.scenario, ref.truth, cameras);
    sim::SatelliteCamera early = cameras[0], late = cameras[0];
    early.first_frame_s -= 0.05;
    late.first_frame_s += 0.05;
    *motion = sim::ApparentTrackPoint(late, ref.truth, frame, ref.scenario.line_of_sight, 1e5).pixel -
              sim::ApparentTrackPoint(early, ref.truth, frame, ref.scenario.line_of_sight, 1e5).pixel;
    const TargetStamp stamp = renderer.ExpectedTarget(0, frame);
    const Moments m = ImageMoments(stamp.electrons, 0.0, stamp.x0, stamp.y0);
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (int j = 0; j < stamp.electrons.rows; ++j) {
      for (int i = 0; i < stamp.electrons.cols; ++i) {
        const Eigen::Vector2d d = Eigen::Vector2d(stamp.x0 + i, stamp.y0 + j) - m.centroid;
        cov += stamp.electrons(j, i) * d * d.transpose();
      }
    }
    return Eigen::Matrix2d(cov / m.sum);
  };
  Eigen::Vector2d motion;
  const Eigen::Matrix2d still = second_moments(1, &motion);
  const Eigen::Matrix2d smeared = second_moments(32, &motion);
  ASSERT_GT(motion.norm(), 0.1);  // px in 0.1 s (terminal phase, ~1.5 px/s)
  const Eigen::Vector2d along = motion.normalized();
  const Eigen::Vector2d across(-along.y(), along.x());
  const double expected = motion.squaredNorm() / 12.0 * (1.0 - 1.0 / (32.0 * 32.0));  // 32 samples
  EXPECT_NEAR(along.dot((smeared - still) * along) / expected, 1.0, 0.05);
  EXPECT_NEAR(across.dot((smeared - still) * across), 0.0, 0.02 * expected);
}

// data/scenarios/paper_dark_body.yaml: the same flight with a dark body
// after burn-out: plume in boost, nothing in midcourse, reentry heating late.
TEST(FrameRenderer, DarkBodyScenario) {
  const ConfigReader root = ConfigReader::FromFile(testutil::DataPath("scenarios/paper_dark_body.yaml"));
  const sim::Scenario scenario = sim::ParseScenario(root);
  const RenderConfig config = ParseRenderConfig(root, scenario);
  EXPECT_EQ(config.target.body_intensity_w_per_sr, 0.0);
  const rendertest::Reference& ref = Paper();
  EXPECT_EQ(scenario.seed, ref.scenario.seed);
  // The phases of this file's own flight (its vehicle may differ from
  // paper.yaml's). Late in boost, above the burn-through, the plume is bright.
  rendertest::Reference dark;
  dark.scenario = scenario;
  dark.config = config;
  dark.truth = sim::SimulateScenario(scenario);
  dark.cameras = sim::BuildCameras(scenario, dark.truth);
  const FrameRenderer renderer(config, scenario, dark.truth, dark.cameras);
  EXPECT_GT(renderer.Truth(0, FrameNear(dark, 0, 0.9 * dark.truth.BurnoutTime())).peak_snr, 100.0);
  const FrameTruth midcourse = renderer.Truth(0, rendertest::MidcourseFrame(dark));
  EXPECT_EQ(midcourse.phase, sim::Phase::kMidcourse);
  EXPECT_TRUE(midcourse.visible);  // geometrically, but it emits (almost) nothing: only
  EXPECT_LT(midcourse.signal_e, 1.0);  // the reentry heating of ~1e-11 kg/m^3 of air
  EXPECT_LT(midcourse.peak_snr, 1e-3);
  EXPECT_GT(renderer.Truth(0, rendertest::TerminalFrame(dark)).peak_snr, 10.0);
}

// Issue 25 (the atmosphere hides the low plume). Without a render.atmosphere
// section nothing is absorbed, and a section with zero optical depth draws
// the same bytes as none (transmission exactly 1, nothing else moves).
TEST(FrameRenderer, Issue25WithoutAtmosphereNothingIsAbsorbed) {
  const rendertest::Reference& ref = Paper();
  const long long frame = FrameNear(ref, 0, BoostTimeAtHeight(ref, 6000.0));
  const std::vector<sim::SatelliteCamera> cameras = {WindowAround(ref, 0, frame, 64, 64, 0.3, 0.6)};
  RenderConfig clear = ref.config;
  clear.atmosphere->zenith_optical_depth = 0.0;
  const FrameRenderer none(WithoutAtmosphere(ref.config), ref.scenario, ref.truth, cameras);
  const FrameRenderer zero(clear, ref.scenario, ref.truth, cameras);
  const FrameTruth a = none.Truth(0, frame), b = zero.Truth(0, frame);
  EXPECT_EQ(a.transmission, 1.0);
  EXPECT_EQ(b.transmission, 1.0);
  EXPECT_EQ(a.signal_e, b.signal_e);
  EXPECT_EQ(a.centroid_px, b.centroid_px);
  EXPECT_GT(a.peak_snr, 100.0);  // the unabsorbed plume is bright from the pad on
  EXPECT_EQ(cv::countNonZero(none.Render(0, frame).pixels != zero.Render(0, frame).pixels), 0);
}

// A point target at a known height (the reentry heating ~10 s before
// impact, ~20 km; the plume is long gone): with one sub-exposure at t_s the
// drawn electrons are the unabsorbed ones times FrameTruth::transmission,
// which is exp(-tau0 exp(-h / H) AirMass) at the body's height and the
// elevation of the satellite above its geodetic horizon.
TEST(FrameRenderer, Issue25PointTargetElectronsTimesTransmission) {
  const rendertest::Reference& ref = Paper();
  const long long frame = rendertest::TerminalFrame(ref);
  const std::vector<sim::SatelliteCamera> cameras = {WindowAround(ref, 0, frame, 48, 48, 0.4, 0.4)};
  RenderConfig config = WithoutPatterns(ref.config);
  for (const int samples : {1, 8}) {
    config.sampling.exposure_samples = samples;
    const FrameRenderer with(config, ref.scenario, ref.truth, cameras);
    const FrameRenderer without(WithoutAtmosphere(config), ref.scenario, ref.truth, cameras);
    const FrameTruth tw = with.Truth(0, frame), to = without.Truth(0, frame);
    ASSERT_EQ(tw.phase, sim::Phase::kTerminal);
    ASSERT_EQ(tw.intensity.plume_w_per_sr, 0.0);
    // Independently: height, geodetic up and the direction to the satellite.
    const Eigen::Vector3d x = ref.truth.PositionAt(tw.emit_time_s);
    const sim::Geodetic g = sim::GeodeticFromEcef(x);
    const Eigen::Vector3d up = sim::EnuFromEcef(g.latitude_rad, g.longitude_rad).row(2).transpose();
    const double sin_e = up.dot((cameras[0].position_ecef - x).normalized());
    const AtmosphereConfig& a = *config.atmosphere;
    const double expected = std::exp(
        -a.zenith_optical_depth * std::exp(-g.height_m / a.absorber_scale_height_m) *
        ChapmanAirMass((kAbsorberShellRadiusM + g.height_m) / a.absorber_scale_height_m, sin_e));
    EXPECT_NEAR(tw.transmission, expected, 1e-6);  // apparent vs geometric direction: ~1e-5 rad
    EXPECT_GT(g.height_m, 15000.0);
    EXPECT_LT(g.height_m, 25000.0);
    EXPECT_GT(tw.transmission, 0.2);  // a frame where the absorption matters
    EXPECT_LT(tw.transmission, 0.9);
    EXPECT_EQ(to.transmission, 1.0);
    // 1 sub-exposure: the same line of sight as the truth's. 8: the height
    // changes by ~110 m over the 0.05 s exposure, tau by ~3 %.
    EXPECT_NEAR(tw.signal_e / to.signal_e, tw.transmission, samples == 1 ? 1e-12 : 2e-3);
    EXPECT_NEAR((tw.centroid_px - to.centroid_px).norm(), 0.0, samples == 1 ? 1e-12 : 2e-3);
    const TargetStamp stamp = with.ExpectedTarget(0, frame);
    const Moments m = ImageMoments(stamp.electrons, 0.0, stamp.x0, stamp.y0);
    EXPECT_NEAR(m.sum / tw.signal_e, 1.0, 0.005);
    if (samples == 1) {
      std::printf("terminal frame: body at %.0f m, elevation %.2f deg, transmission %.4f\n", g.height_m,
                  RadToDeg(std::asin(sin_e)), tw.transmission);
    }
  }
}

// During boost the plume trails the body downward, so each plume sample,
// drawn with the transmission at its own height, is absorbed more than the
// body and the further down the more: the drawn electrons fall short of
// body-transmission x unabsorbed, and the centroid (the truth's and the
// drawn image's) moves toward the body.
TEST(FrameRenderer, Issue25PlumeAbsorbedMoreLowDownCentroidMovesToTheBody) {
  const rendertest::Reference& ref = Paper();
  const long long frame = FrameNear(ref, 0, BoostTimeAtHeight(ref, 16000.0));
  const std::vector<sim::SatelliteCamera> cameras = {WindowAround(ref, 0, frame, 64, 64, 0.3, 0.6)};
  const RenderConfig config = WithoutPatterns(ref.config);
  const FrameRenderer with(config, ref.scenario, ref.truth, cameras);
  const FrameRenderer without(WithoutAtmosphere(config), ref.scenario, ref.truth, cameras);
  const FrameTruth tw = with.Truth(0, frame), to = without.Truth(0, frame);
  ASSERT_EQ(tw.phase, sim::Phase::kBoost);
  EXPECT_GT(tw.transmission, 0.05);
  EXPECT_LT(tw.transmission, 0.5);  // below the burn-through
  EXPECT_LT(tw.signal_e, 0.9 * tw.transmission * to.signal_e);
  const double trail_with = (tw.centroid_px - tw.body_px).norm();
  const double trail_without = (to.centroid_px - to.body_px).norm();
  EXPECT_LT(trail_with, 0.8 * trail_without);
  EXPECT_GT(trail_without, 0.3);
  // The truth centroid and signal are those of what is drawn.
  const TargetStamp stamp = with.ExpectedTarget(0, frame);
  const Moments m = ImageMoments(stamp.electrons, 0.0, stamp.x0, stamp.y0);
  EXPECT_LT((m.centroid - tw.centroid_px).norm(), 0.01);
  EXPECT_NEAR(m.sum / tw.signal_e, 1.0, 0.005);

  // Blob by blob: the ratio with / without is each source's transmission.
  // The body (PSF-sized blob) leads each sub-exposure; its plume samples
  // follow, ever lower, so ever more absorbed; the lowest is l = 4 e-folding
  // lengths down the axis (-v), l * plume_length_m * v_up / |v| below.
  const std::vector<Blob> bw = with.TargetBlobs(0, frame), bo = without.TargetBlobs(0, frame);
  ASSERT_EQ(bw.size(), bo.size());
  const double psf = config.optics.psf_sigma_px;
  double body_ratio = 0.0, previous = 0.0, lowest_ratio = 0.0;
  int bodies = 0, segments = 0;  // segments: plume samples of the last sub-exposure
  for (size_t i = 0; i < bw.size(); ++i) {
    const double ratio = bw[i].electrons / bo[i].electrons;
    if (bw[i].sigma_px == psf) {
      body_ratio = previous = ratio;
      ++bodies;
      segments = 0;
      continue;
    }
    EXPECT_LT(ratio, previous) << i;
    previous = lowest_ratio = ratio;
    ++segments;
  }
  EXPECT_EQ(bodies, config.sampling.exposure_samples);
  // tau(h + dh) = tau(h) exp(-dh / H): the last sample's drop, from its ratio.
  const double scale_m = config.atmosphere->absorber_scale_height_m;
  const double drop_m = scale_m * std::log(std::log(lowest_ratio) / std::log(body_ratio));
  const sim::TrajectoryState state = ref.truth.StateAt(tw.emit_time_s);
  const sim::Geodetic g = sim::GeodeticFromEcef(state.position_ecef);
  const Eigen::Vector3d up = sim::EnuFromEcef(g.latitude_rad, g.longitude_rad).row(2).transpose();
  const double l_last = config.sampling.plume_extent_lengths * (1.0 - 0.5 / segments);
  const double expected_drop_m =
      l_last * config.target.plume_length_m * up.dot(state.velocity_ecef) / state.velocity_ecef.norm();
  EXPECT_NEAR(drop_m / expected_drop_m, 1.0, 0.02);  // the last sub-exposure against the middle
  std::printf("boost frame at %.0f m: transmission %.3f at the body, %.3f at the plume's end %.0f m lower; "
              "trail %.2f px -> %.2f px\n",
              g.height_m, tw.transmission, lowest_ratio, drop_m, trail_without, trail_with);
}

// The reference scenario: the plume is hidden on the pad and appears once
// it climbs to ~9 km (T ~ 1e-3 of a plume ~1e3 times the detection limit),
// tens of seconds after launch, in both cameras; the burn-through (T = 0.5)
// follows at ~18 km.
TEST(FrameRenderer, Issue25LowPlumeHiddenUntilItClimbs) {
  const rendertest::Reference& ref = Paper();
  const FrameRenderer renderer(WithoutPatterns(ref.config), ref.scenario, ref.truth, ref.cameras);
  for (size_t c = 0; c < ref.cameras.size(); ++c) {
    double first_s = -1.0, burn_through_s = -1.0;
    for (double t = 1.0; t < ref.truth.BurnoutTime(); t += 0.5) {
      const FrameTruth truth = renderer.Truth(c, FrameNear(ref, c, t));
      ASSERT_TRUE(truth.visible);
      if (first_s < 0.0 && truth.peak_snr > 5.0) first_s = truth.t_s;
      if (burn_through_s < 0.0 && truth.transmission > 0.5) burn_through_s = truth.t_s;
    }
    const auto height_at = [&](double t) { return sim::EllipsoidHeight(ref.truth.PositionAt(t)); };
    std::printf("%s: peak SNR > 5 from t = %.1f s (%.1f km), T > 0.5 from t = %.1f s (%.1f km)\n",
                ref.cameras[c].id.c_str(), first_s, height_at(first_s) / 1e3, burn_through_s,
                height_at(burn_through_s) / 1e3);
    EXPECT_GT(first_s, 20.0);  // tens of seconds after launch
    EXPECT_GT(height_at(first_s), 7000.0);
    EXPECT_LT(height_at(first_s), 12000.0);
    EXPECT_GT(height_at(burn_through_s), 15000.0);
    EXPECT_LT(height_at(burn_through_s), 20000.0);
  }
}

}  // namespace
}  // namespace irtrack::render
