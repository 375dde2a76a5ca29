// SPDX-License-Identifier: MIT
// Apparent line of sight: the light-time equation solved in the inertial
// frame, the geometric direction with both corrections off, the size of the
// light-time and aberration shifts on the reference scenario, and the Jet
// path against numeric differences.
#include "sim/line_of_sight.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/frames.h"
#include "tests/sim/sim_fixtures.h"
#include "tests/testutil/numeric_diff.h"
#include "tests/testutil/testutil.h"

namespace irtrack::sim {
namespace {

using testing::PaperCameras;
using testing::PaperTruth;
using testutil::EigenNear;
using testutil::PrintFigure;

ApparentLos<double> Los(const SatelliteCamera& camera, double t_r, const LosOptions& options) {
  const TruthTrajectory& truth = PaperTruth();
  return ApparentLineOfSight<double>(camera.position_ecef, t_r, [&](double t) { return truth.PositionAt(t); },
                                     options);
}

std::vector<double> FrameTimes(const SatelliteCamera& camera, double step_s) {
  std::vector<double> times;
  const double end = PaperTruth().ImpactTime();
  for (double t = camera.first_frame_s + 1.0; t < end; t += step_s) times.push_back(t);
  return times;
}

TEST(ApparentLineOfSight, SolvesTheLightTimeEquationInTheInertialFrame) {
  const TruthTrajectory& truth = PaperTruth();
  double max_residual_s = 0.0, max_range_m = 0.0, light_time = 0.0;
  for (const SatelliteCamera& camera : PaperCameras()) {
    for (const double t_r : FrameTimes(camera, 2.5)) {
      const ApparentLos<double> los = Los(camera, t_r, LosOptions{});
      // Written out independently: both ends in ECI (frames.h), the target
      // at emission, the satellite at reception.
      const Eigen::Vector3d x_eci = EciFromEcefPosition(los.emit_time_s, truth.PositionAt(los.emit_time_s));
      const Eigen::Vector3d s_eci = EciFromEcefPosition(t_r, camera.position_ecef);
      const double residual_s = (t_r - los.emit_time_s) - (x_eci - s_eci).norm() / kSpeedOfLight;
      EXPECT_LT(std::abs(residual_s), 1e-9) << t_r;
      max_residual_s = std::max(max_residual_s, std::abs(residual_s));
      // The reported range is that light path.
      max_range_m = std::max(max_range_m, std::abs(los.range_m - (x_eci - s_eci).norm()));
      light_time = std::max(light_time, t_r - los.emit_time_s);
    }
  }
  PrintFigure("light-time equation max residual", max_residual_s, "s");
  PrintFigure("range vs inertial light path, max difference", max_range_m, "m");
  PrintFigure("longest light time", light_time, "s");
  EXPECT_LT(max_range_m, 1e-6);
  EXPECT_GT(light_time, 0.11);  // GEO to mid-latitude: ~37,500 km / c
  EXPECT_LT(light_time, 0.14);
}

TEST(ApparentLineOfSight, WithBothSwitchesOffIsTheGeometricDirection) {
  const TruthTrajectory& truth = PaperTruth();
  const LosOptions off{false, false};
  for (const SatelliteCamera& camera : PaperCameras()) {
    for (const double t_r : FrameTimes(camera, 50.0)) {
      const ApparentLos<double> los = Los(camera, t_r, off);
      const Eigen::Vector3d d = truth.PositionAt(t_r) - camera.position_ecef;
      EXPECT_EQ(los.emit_time_s, t_r);
      EXPECT_THAT(los.direction_ecef, EigenNear(Eigen::Vector3d(d.normalized()), 1e-16));
      EXPECT_NEAR(los.range_m, d.norm(), 1e-7);
    }
  }
}

TEST(ApparentLineOfSight, AberrationIsTheFirstOrderVelocityShift) {
  // Aberration alone: u' = (u + v_sat/c) / |u + v_sat/c|, v_sat = w x s.
  const SatelliteCamera& camera = PaperCameras()[0];
  const double t_r = 300.0;
  const ApparentLos<double> geometric = Los(camera, t_r, LosOptions{false, false});
  const ApparentLos<double> aberrated = Los(camera, t_r, LosOptions{false, true});
  const Eigen::Vector3d beta = camera.InertialVelocityEcef() / kSpeedOfLight;
  EXPECT_THAT(aberrated.direction_ecef,
              EigenNear(Eigen::Vector3d((geometric.direction_ecef + beta).normalized()), 1e-16));
  // Its size: tan(shift) = beta sin(theta) / (1 + beta cos(theta)), theta
  // between u and v_sat; ~ |beta| sin(theta) = 1.03e-5 rad (the beta^2 term
  // is 2e-12 rad here).
  const Eigen::Vector3d u = geometric.direction_ecef, u_ab = aberrated.direction_ecef;
  const double angle = std::atan2(u.cross(u_ab).norm(), u.dot(u_ab));
  const double sin_theta = u.cross(beta.normalized()).norm(), cos_theta = u.dot(beta.normalized());
  const double expected = std::atan2(beta.norm() * sin_theta, 1.0 + beta.norm() * cos_theta);
  EXPECT_NEAR(angle, expected, 1e-15);
  PrintFigure("aberration angle at t = 300 s", angle, "rad");
  // Towards the satellite's motion (east): the apparent direction gains a
  // component along v_sat.
  EXPECT_GT(aberrated.direction_ecef.dot(beta), geometric.direction_ecef.dot(beta));
}

TEST(ApparentLineOfSight, LightTimeAndAberrationShiftsOnThePaperScenario) {
  // Pixel shift of each correction alone against the geometric projection,
  // over the flight, for both cameras. Light time: the target's ECEF motion
  // during ~0.125 s plus the Earth's rotation under the light path;
  // aberration: 3.09 km/s / c = 1.03e-5 rad against 2.73e-5 rad per pixel.
  std::vector<double> lt_shift, ab_shift;
  for (const SatelliteCamera& camera : PaperCameras()) {
    for (const double t_r : FrameTimes(camera, 0.5)) {
      const auto geo = camera.PixelFromDirection(Los(camera, t_r, LosOptions{false, false}).direction_ecef);
      const auto lt = camera.PixelFromDirection(Los(camera, t_r, LosOptions{true, false}).direction_ecef);
      const auto ab = camera.PixelFromDirection(Los(camera, t_r, LosOptions{false, true}).direction_ecef);
      ASSERT_TRUE(geo && lt && ab);
      lt_shift.push_back((*lt - *geo).norm());
      ab_shift.push_back((*ab - *geo).norm());
    }
  }
  auto stats = [](std::vector<double> v, const std::string& name) {
    std::sort(v.begin(), v.end());
    PrintFigure(name + " shift, min", v.front(), "px");
    PrintFigure(name + " shift, median", v[v.size() / 2], "px");
    PrintFigure(name + " shift, max", v.back(), "px");
    return std::array<double, 3>{v.front(), v[v.size() / 2], v.back()};
  };
  const auto lt = stats(lt_shift, "light-time");
  const auto ab = stats(ab_shift, "aberration");
  // The "~0.3-0.4 px each": both corrections matter at the 0.1 px
  // centroid level and neither may be dropped.
  // The light-time shift grows with the target's ECEF speed (0.05 px on the
  // pad: only the Earth's rotation under the light path).
  EXPECT_GT(lt[1], 0.2);
  EXPECT_GT(lt[2], 0.3);
  EXPECT_LT(lt[2], 0.5);
  EXPECT_GT(ab[0], 0.2);
  EXPECT_LT(ab[2], 0.5);
}

// A ballistic-like target motion with its ECEF state at t0 as parameters:
// x(t) = p + v (t - t0) + a (t - t0)^2 / 2 (a fixed), for any scalar type.
template <typename T>
struct QuadraticMotion {
  const T* state;  // p (3), v (3)
  double t0;
  Eigen::Vector3d a;
  template <typename S>
  Vector3<T> operator()(const S& t) const {
    const T dt = T(t) - T(t0);
    Vector3<T> x;
    for (int i = 0; i < 3; ++i) x[i] = state[i] + state[3 + i] * dt + T(0.5 * a[i]) * dt * dt;
    return x;
  }
};

TEST(ApparentLineOfSight, JetMatchesDoubleAndNumericDerivatives) {
  using Jet = ceres::Jet<double, 6>;
  const SatelliteCamera& camera = PaperCameras()[1];
  const TruthTrajectory& truth = PaperTruth();
  double max_rel = 0.0;
  for (const double t_r : {150.0, 335.0, 560.0}) {
    const TrajectoryState s = truth.StateAt(t_r - 0.125);
    double x0[6];
    for (int i = 0; i < 3; ++i) {
      x0[i] = s.position_ecef[i];
      x0[3 + i] = s.velocity_ecef[i];
    }
    const double t0 = s.t_s;
    Jet xj[6];
    for (int i = 0; i < 6; ++i) xj[i] = Jet(x0[i], i);
    const QuadraticMotion<Jet> motion_jet{xj, t0, s.acceleration_ecef};
    const ApparentLos<Jet> los_jet = ApparentLineOfSight<Jet>(camera.position_ecef, t_r, motion_jet, LosOptions{});
    const QuadraticMotion<double> motion{x0, t0, s.acceleration_ecef};
    const ApparentLos<double> los = ApparentLineOfSight<double>(camera.position_ecef, t_r, motion, LosOptions{});
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(los_jet.direction_ecef[i].a, los.direction_ecef[i], 1e-15);
    EXPECT_NEAR(los_jet.emit_time_s.a, los.emit_time_s, 1e-15 * t_r);
    // t_e = t_r - range / c: d t_e / d x = -(d range / d x) / c.
    EXPECT_THAT(Eigen::VectorXd(los_jet.emit_time_s.v),
                EigenNear(Eigen::VectorXd(-los_jet.range_m.v / kSpeedOfLight),
                          1e-9 * los_jet.emit_time_s.v.norm()));  // t_e uses the previous iterate
    // Pixel (u, v) and light path c (t_r - t_e) as functions of the 6-state
    // (the range, not t_e itself: t_e ~ 300 s carries 6e-14 s of rounding,
    // too much against its 3e-9 s/m derivative).
    const auto f = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
      const QuadraticMotion<double> m{x.data(), t0, s.acceleration_ecef};
      const ApparentLos<double> l = ApparentLineOfSight<double>(camera.position_ecef, t_r, m, LosOptions{});
      const Eigen::Vector2d p = *camera.PixelFromDirection(l.direction_ecef);
      Eigen::VectorXd out(3);
      out << p, l.range_m;
      return out;
    };
    Eigen::VectorXd x(6), step(6);
    x << x0[0], x0[1], x0[2], x0[3], x0[4], x0[5];
    step << 10.0, 10.0, 10.0, 0.1, 0.1, 0.1;  // [m], [m/s]: 1e-2 px, the map is near linear
    const Eigen::MatrixXd numeric = testutil::NumericJacobian(f, x, step);
    // The same pixel through the templated projection with Jets.
    const Vector3<Jet> d_cam = camera.cam_from_ecef.cast<Jet>() * los_jet.direction_ecef;
    const Jet k[4] = {Jet(camera.intrinsics[0]), Jet(camera.intrinsics[1]), Jet(camera.intrinsics[2]),
                      Jet(camera.intrinsics[3])};
    Jet uv[2];
    ASSERT_TRUE(PinholeModel::PixelFromCam(k, d_cam.data(), uv));
    Eigen::MatrixXd jet(3, 6);
    jet.row(0) = uv[0].v.transpose();
    jet.row(1) = uv[1].v.transpose();
    jet.row(2) = los_jet.range_m.v.transpose();
    // Rows have different units: compare each against its own scale.
    // Rounding of pixels ~1e-13 px / 10 m against entries ~1e-3 px/m; of
    // the range ~1e-8 m / 10 m against entries ~1.
    for (int r = 0; r < 3; ++r) {
      const double rel = testutil::MaxRelativeError(Eigen::MatrixXd(jet.row(r)), Eigen::MatrixXd(numeric.row(r)));
      EXPECT_LT(rel, 1e-6) << "row " << r << " at " << t_r;
      max_rel = std::max(max_rel, rel);
    }
    // Physics: 1 km across the line of sight is ~1 px (1023 m/px).
    EXPECT_GT(jet.row(0).head<3>().norm(), 0.8e-3);
    EXPECT_LT(jet.row(0).head<3>().norm(), 1.2e-3);
  }
  PrintFigure("line of sight Jet vs numeric derivative, max relative error", max_rel);
}

}  // namespace
}  // namespace irtrack::sim
