// SPDX-License-Identifier: MIT
// Estimator speed on the reference scenario (issue 5): tracks -> estimate
// (the fit, its covariance and the impact prediction), for the ballistic
// window (~9,700 observations) and the first 60 s (~1,100), from synthetic
// 0.1 px detections of the paper.yaml truth; and one propagation with
// sensitivities, the unit of work of a Jacobian evaluation. The boost fit
// (issue 25: <= 0.5 s a run on one core): the body's track from 18 km (the
// burn-through) to 3 s after the cut-off, 0.05 px, with a plume flux that
// fades into a body glowing at 1.5 % of it.
#include <benchmark/benchmark.h>

#include <random>

#include "apps/scenario_file.h"
#include "estimate/boost_run.h"
#include "estimate/estimation_run.h"
#include "sim/scenario.h"

namespace irtrack {
namespace {

struct World {
  apps::ScenarioFile file;
  sim::TruthTrajectory truth;
  std::vector<sim::SatelliteCamera> cameras;
  std::vector<Track> tracks;
};

const World& GetWorld() {
  static const World* world = [] {
    auto* w = new World;
    w->file = apps::LoadScenarioFile(std::string(IRTRACK_SOURCE_DIR) + "/data/scenarios/paper.yaml");
    w->truth = sim::SimulateScenario(w->file.sim);
    w->cameras = sim::BuildCameras(w->file.sim, w->truth);
    std::mt19937_64 rng(5);
    std::normal_distribution<double> noise(0.0, 0.1);
    for (const sim::SatelliteCamera& camera : w->cameras) {
      Track track{1, camera.id, {}};
      for (long long k = 0; k < camera.num_frames; ++k) {
        const sim::TrackPoint p = sim::ApparentTrackPoint(camera, w->truth, k, w->file.sim.line_of_sight,
                                                          w->file.sim.earth_margin_m);
        if (!p.visible) continue;
        Detection d;
        d.camera_id = camera.id;
        d.frame_index = k;
        d.t_s = p.t_s;
        d.pixel = p.pixel + Eigen::Vector2d(noise(rng), noise(rng));
        d.pixel_covariance = 0.01 * Eigen::Matrix2d::Identity();
        track.detections.push_back(d);
      }
      w->tracks.push_back(std::move(track));
    }
    return w;
  }();
  return *world;
}

void BM_Estimate(benchmark::State& state, const char* window, const char* method) {
  const World& w = GetWorld();
  estimate::EstimationConfig config = w.file.estimate;
  config.window = estimate::WindowOptions::Parse(window, "bench");
  const estimate::BurnoutEstimate burnout{w.truth.BurnoutTime(), 0.05};
  int observations = 0;
  double error_m = 0.0;
  for (auto _ : state) {
    const estimate::EstimationResult r = estimate::RunEstimation(w.tracks, w.cameras, burnout, config, w.file.sim, method);
    if (!r.IsUsable()) state.SkipWithError(r.Failure().c_str());
    observations = r.estimate.summary.num_observations;
    error_m = (r.impact.position_ecef - w.truth.Event("impact").state.position_ecef).norm();
    benchmark::DoNotOptimize(r.impact.t_s);
  }
  state.counters["observations"] = observations;
  state.counters["impact_error_m"] = error_m;
}
BENCHMARK_CAPTURE(BM_Estimate, ballistic_subpixel, "ballistic", "subpixel")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Estimate, first60_subpixel, "first:60", "subpixel")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Estimate, ballistic_paper, "ballistic", "paper")->Unit(benchmark::kMillisecond);

void BM_EstimateBoost(benchmark::State& state) {
  const World& w = GetWorld();
  const double t_bo = w.truth.BurnoutTime();
  const double t_cut = t_bo + 0.125;  // the frame clock: one light time later
  std::mt19937_64 rng(25);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<Track> tracks;
  for (const sim::SatelliteCamera& camera : w.cameras) {
    Track track{1, camera.id, {}};
    for (long long k = 0; k < camera.num_frames; ++k) {
      const sim::TrackPoint p = sim::ApparentTrackPoint(camera, w.truth, k, w.file.sim.line_of_sight,
                                                        w.file.sim.earth_margin_m);
      if (!p.visible || p.t_s > t_bo + 3.0) continue;
      if (sim::EllipsoidHeight(w.truth.PositionAt(p.t_s)) < 18e3) continue;
      Detection d;
      d.camera_id = camera.id;
      d.frame_index = k;
      d.t_s = p.t_s;
      d.pixel = p.pixel + Eigen::Vector2d(noise(rng), noise(rng));
      d.pixel_covariance = 0.0025 * Eigen::Matrix2d::Identity();
      d.flux_e = p.t_s < t_cut ? 7e6 : 7e6 * std::exp(-(p.t_s - t_cut) / 0.5) + 1e5;
      d.snr = 1000.0;
      track.detections.push_back(d);
    }
    tracks.push_back(std::move(track));
  }
  const estimate::BurnoutEstimate burnout{t_cut, 0.003};
  int observations = 0, iterations = 0;
  double launch_error_m = 0.0;
  for (auto _ : state) {
    const estimate::BoostRunResult r =
        estimate::RunBoostEstimation(tracks, w.cameras, burnout, w.file.estimate, w.file.sim);
    if (!r.IsUsable()) state.SkipWithError(r.Failure().c_str());
    observations = r.estimate.summary.num_observations;
    iterations = r.estimate.summary.iterations;
    launch_error_m = sim::GeodesicInverse(r.estimate.launch,
                                          sim::GeodeticFromEcef(w.truth.Event("launch").state.position_ecef))
                         .distance_m;
    benchmark::DoNotOptimize(r.estimate.burnout_state[0]);
  }
  state.counters["observations"] = observations;
  state.counters["iterations"] = iterations;
  state.counters["launch_error_m"] = launch_error_m;
}
BENCHMARK(BM_EstimateBoost)->Unit(benchmark::kMillisecond);

void BM_PropagateWithSensitivities(benchmark::State& state) {
  const World& w = GetWorld();
  const double epoch = w.truth.BurnoutTime() + 3.0;
  const sim::TrajectoryState s = w.truth.StateAt(epoch);
  std::vector<double> times;
  for (const Track& t : w.tracks) {
    for (const Detection& d : t.detections) {
      if (d.t_s >= epoch && d.t_s < epoch + 480.0) times.push_back(d.t_s);
    }
  }
  const sim::BallisticModel model = estimate::MakeDynamics(w.file.estimate, w.file.sim);
  using Jet = ceres::Jet<double, 7>;
  sim::Vector6<Jet> x0;
  for (int i = 0; i < 3; ++i) {
    x0[i] = Jet(s.position_ecef[i], i);
    x0[3 + i] = Jet(s.velocity_ecef[i], 3 + i);
  }
  for (auto _ : state) {
    const auto xs = sim::PropagateToTimes(model, epoch, x0, times, Jet(1.0, 6));
    benchmark::DoNotOptimize(xs.back()[0].a);
  }
  state.counters["times"] = static_cast<double>(times.size());
}
BENCHMARK(BM_PropagateWithSensitivities)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace irtrack

BENCHMARK_MAIN();
