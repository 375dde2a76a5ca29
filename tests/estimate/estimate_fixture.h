// SPDX-License-Identifier: MIT
// A shared, lazily built reference world for the estimator tests: the
// paper.yaml truth and cameras, and synthetic detections (the apparent
// projection of the truth, optionally with Gaussian noise of a given sigma).
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "apps/scenario_file.h"
#include "core/detection.h"
#include "estimate/cost_functions.h"
#include "estimate/estimation_config.h"
#include "estimate/observation.h"
#include "sim/scenario.h"
#include "tests/testutil/testutil.h"

namespace irtrack::testutil {

struct ReferenceWorld {
  apps::ScenarioFile file;
  sim::TruthTrajectory truth;
  std::vector<sim::SatelliteCamera> cameras;
};

inline const ReferenceWorld& PaperWorld() {
  static const ReferenceWorld* world = [] {
    auto* w = new ReferenceWorld;
    w->file = apps::LoadScenarioFile(DataPath("scenarios/paper.yaml"));
    w->truth = sim::SimulateScenario(w->file.sim);
    w->cameras = sim::BuildCameras(w->file.sim, w->truth);
    return w;
  }();
  return *world;
}

// The estimator's model of the reference world (its cameras, the dynamics
// of `drag`, the truth's line-of-sight options) at `epoch_s`.
inline estimate::ProblemModel ModelFor(const ReferenceWorld& world, double epoch_s,
                                       estimate::EstimationConfig::Drag drag =
                                           estimate::EstimationConfig::Drag::kVehicle) {
  estimate::EstimationConfig config;
  config.drag = drag;
  estimate::ProblemModel model;
  model.cameras = world.cameras;
  model.dynamics = estimate::MakeDynamics(config, world.file.sim);
  model.los = world.file.sim.line_of_sight;
  model.epoch_s = epoch_s;
  return model;
}

// The truth's ECEF state at t [m, m/s].
inline sim::Vector6<double> TrueState(const ReferenceWorld& world, double t) {
  const sim::TrajectoryState s = world.truth.StateAt(t);
  sim::Vector6<double> x;
  x << s.position_ecef, s.velocity_ecef;
  return x;
}

// One track per camera of the truth's apparent positions in [t0, t1], with
// N(0, sigma^2) noise per axis from `rng` (sigma 0: perfect), plus, when
// correlated_sigma_px > 0, a first-order Gauss-Markov error per axis of that
// sigma and time constant (the detections' covariance still says sigma_px
// alone, as a detector's would).
inline std::vector<Track> SyntheticTracks(const ReferenceWorld& world, double t0, double t1,
                                          double sigma_px, std::mt19937_64* rng,
                                          double correlated_sigma_px = 0.0, double correlation_time_s = 1.0) {
  std::vector<Track> tracks;
  std::normal_distribution<double> noise(0.0, 1.0);
  for (const sim::SatelliteCamera& camera : world.cameras) {
    Eigen::Vector2d colored = Eigen::Vector2d::Zero();
    if (correlated_sigma_px > 0.0) colored = correlated_sigma_px * Eigen::Vector2d(noise(*rng), noise(*rng));
    double t_prev = 0.0;
    bool first = true;
    Track track;
    track.track_id = 1;
    track.camera_id = camera.id;
    for (long long k = 0; k < camera.num_frames; ++k) {
      const double t = camera.FrameTime(k);
      if (t < t0 || t > t1) continue;
      const sim::TrackPoint p = sim::ApparentTrackPoint(camera, world.truth, k, world.file.sim.line_of_sight,
                                                        world.file.sim.earth_margin_m);
      if (!p.visible) continue;
      Detection d;
      d.camera_id = camera.id;
      d.frame_index = k;
      d.t_s = t;
      d.pixel = p.pixel;
      if (sigma_px > 0.0) d.pixel += sigma_px * Eigen::Vector2d(noise(*rng), noise(*rng));
      if (correlated_sigma_px > 0.0) {
        if (!first) {
          const double phi = std::exp(-(t - t_prev) / correlation_time_s);
          colored = phi * colored +
                    correlated_sigma_px * std::sqrt(1.0 - phi * phi) * Eigen::Vector2d(noise(*rng), noise(*rng));
        }
        first = false;
        t_prev = t;
        d.pixel += colored;
      }
      const double s2 = sigma_px > 0.0 ? sigma_px * sigma_px : 0.01;
      d.pixel_covariance = s2 * Eigen::Matrix2d::Identity();
      track.detections.push_back(d);
    }
    tracks.push_back(std::move(track));
  }
  return tracks;
}

}  // namespace irtrack::testutil
