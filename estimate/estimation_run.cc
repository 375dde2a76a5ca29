// SPDX-License-Identifier: MIT
#include "estimate/estimation_run.h"

#include <chrono>
#include <limits>

#include "core/error.h"

namespace irtrack::estimate {

std::string EstimationResult::Failure() const {
  if (!estimate.summary.IsUsable()) return estimate.summary.failure;
  if (!impact.valid) return "impact prediction failed: " + impact.failure;
  return "";
}

std::optional<double> PredictDescentThrough(const sim::BallisticModel& model, double epoch_s,
                                            const sim::Vector6<double>& state, double altitude_m,
                                            double max_flight_s) {
  auto height = [](const sim::Vector6<double>& x) {
    return sim::EllipsoidHeightApprox(sim::Vector3<double>(x.head<3>()));
  };
  sim::Vector6<double> x = state;
  double t = epoch_s;
  constexpr double kStep = 1.0;
  while (t - epoch_s < max_flight_s) {
    const sim::Vector6<double> next = sim::PropagateTo(model, t, x, t + kStep);
    const bool descending = next.head<3>().normalized().dot(next.tail<3>()) < 0.0;
    if (descending && height(x) > altitude_m && height(next) <= altitude_m) {
      double lo = 0.0, hi = kStep;
      for (int i = 0; i < 40; ++i) {
        const double mid = 0.5 * (lo + hi);
        (height(sim::PropagateTo(model, t, x, t + mid)) > altitude_m ? lo : hi) = mid;
      }
      return t + 0.5 * (lo + hi);
    }
    if (height(next) <= 0.0) return std::nullopt;
    x = next;
    t += kStep;
  }
  return std::nullopt;
}

EstimationResult RunEstimation(const std::vector<Track>& tracks,
                               const std::vector<sim::SatelliteCamera>& cameras,
                               const BurnoutEstimate& burnout, const EstimationConfig& config,
                               const sim::Scenario& scenario, const std::string& method) {
  IRTRACK_CHECK(method == "subpixel" || method == "paper") << "method " << method;
  const auto t0 = std::chrono::steady_clock::now();
  EstimationResult result;
  result.method = method;
  result.burnout = burnout;
  result.window = config.window.ToString();
  // The pose the estimator is told: the true one plus the seed's knowledge
  // errors (sim::KnownCameras; the same as `cameras` when they are exact).
  result.model.cameras = sim::KnownCameras(scenario, cameras);
  result.model.dynamics = MakeDynamics(config, scenario);
  result.model.los = MakeLosOptions(config, scenario);
  result.model.epoch_s = burnout.t_s + config.burnout_margin_s;
  result.drag_log_sigma = config.solver.drag_log_sigma;
  const double epoch = result.model.epoch_s;
  constexpr double kForever = std::numeric_limits<double>::infinity();

  // `start`: a state to begin from (the pilot's), else the triangulation.
  // The pilot only finds where the window ends: white errors will do.
  auto fit = [&](const std::vector<Observation>& observations, const sim::Vector6<double>* start,
                 bool pilot = false) {
    EstimateOptions solver = config.solver;
    if (pilot) solver.error_model = EstimateOptions::ErrorModelKind::kWhite;
    return method == "paper" ? EstimatePaperMethod(observations, result.model, solver, config.paper, start)
                             : EstimateTrajectory(observations, result.model, solver, start);
  };
  std::optional<sim::Vector6<double>> pilot_state;

  double begin = epoch, end = kForever;
  switch (config.window.kind) {
    case WindowOptions::Kind::kAll: break;
    case WindowOptions::Kind::kFirst: end = burnout.t_s + config.window.end_after_burnout_s; break;
    case WindowOptions::Kind::kRange:
      begin = burnout.t_s + config.window.start_after_burnout_s;
      end = burnout.t_s + config.window.end_after_burnout_s;
      break;
    case WindowOptions::Kind::kBallistic: {
      // Observations at least kPilotStepS apart per camera (every 4th at
      // 10 Hz, all at 2.5 Hz and below): the pilot predicts when the
      // terminal phase starts, which they do as well as all of them, and the
      // triangulation still finds instants both cameras see.
      constexpr double kPilotStepS = 0.35;
      const std::vector<Observation> all =
          SelectObservations(tracks, result.model.cameras, epoch, epoch + kPilotSpanS);
      std::vector<Observation> sparse;
      std::vector<double> last(cameras.size(), -std::numeric_limits<double>::infinity());
      for (const Observation& o : all) {
        double& t_last = last[static_cast<size_t>(o.camera_index)];
        if (o.t_s - t_last >= kPilotStepS) {
          sparse.push_back(o);
          t_last = o.t_s;
        }
      }
      const TrajectoryEstimate pilot = fit(sparse, nullptr, true);
      if (!pilot.summary.IsUsable()) {
        result.estimate = pilot;
        result.estimate.summary.failure = "pilot fit for the ballistic window: " + pilot.summary.failure;
        return result;
      }
      const std::optional<double> terminal = PredictDescentThrough(
          result.model.dynamics, epoch, pilot.state, scenario.flight.terminal_altitude_m);
      if (terminal) end = *terminal;
      pilot_state = pilot.state;
      break;
    }
  }
  const std::vector<Observation> observations = SelectObservations(tracks, result.model.cameras, begin, end);
  result.window_begin_s = begin;
  result.window_end_s = observations.empty() ? begin : std::min(end, observations.back().t_s);
  result.estimate = fit(observations, pilot_state ? &*pilot_state : nullptr);
  if (result.estimate.summary.IsUsable()) {
    // The pose errors the fit cannot see, in its covariance.
    std::vector<CameraKnowledge>& knowledge = result.knowledge;
    knowledge.clear();
    for (const sim::SatelliteCamera& camera : result.model.cameras) {
      CameraKnowledge k;
      for (const sim::SatelliteConfig& sat : scenario.satellites) {
        if (sat.id != camera.id) continue;
        k.pointing_sigma_rad = sat.knowledge.pointing_sigma_rad;
        k.position_sigma_m = sat.knowledge.position_sigma_m;
      }
      knowledge.push_back(k);
    }
    TrajectoryEstimate& e = result.estimate;
    const bool fits_drag = result.model.dynamics.drag.enabled && config.solver.drag_log_sigma > 0.0;
    try {
      e.consider_covariance = ConsiderCovariance(e.observations, result.model, e.state, e.log_drag_factor,
                                                 fits_drag ? config.solver.drag_log_sigma : 0.0,
                                                 e.error_model, knowledge);
    } catch (const RuntimeFailure& failure) {
      e.summary.failure = std::string("pose-knowledge covariance: ") + failure.what();
    }
    e.full_covariance += e.consider_covariance;
    e.covariance = e.full_covariance.topLeftCorner<6, 6>();
    // The white model's covariance gets the same term, so that "white"
    // differs from the fit's covariance only by the centroid error model
    // (and equals it for a white fit, as a stored estimate reads it back).
    e.white_covariance += e.consider_covariance;
  }
  if (result.estimate.summary.IsUsable()) {
    result.impact = PredictImpact(epoch, result.estimate.state, result.estimate.log_drag_factor,
                                  result.estimate.full_covariance, result.model.dynamics);
  }
  result.run_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace irtrack::estimate
