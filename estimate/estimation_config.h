// SPDX-License-Identifier: MIT
// The `estimate:` section of a scenario file, and how it turns into the
// estimator's dynamics model.
//
//   estimate:
//     burnout_margin_s: 3.0           # epoch = detected burn-out + margin [s]
//     window: ballistic               # ballistic | all | first:SECONDS | START:END
//     drag_model: ballistic_coefficient  # none | ballistic_coefficient | vehicle
//     ballistic_coefficient_kgpm2: 12000 # m / (C_D S), required for ballistic_coefficient
//     ballistic_coefficient_log_sigma: 0.3  # > 0: estimate ln(beta) with this prior
//                                     #   1-sigma (0: beta taken as exact)
//     gravity_degree: 8               # zonal degree of the estimator's gravity (2..8)
//     robust_loss_sigma: 3.0          # Huber threshold [sigma], 0 = none
//     paper_polynomial_degree: 3      # the paper baseline's smoothing degree
//     error_model: gauss_markov       # white | gauss_markov: the centroid errors'
//                                     #   time correlation, fitted to the residuals
//                                     #   (estimate/error_model.h); the paper
//                                     #   baseline is always white
//     error_model_max_lag_s: 30       # longest residual lag the model is fitted to
//     error_model_normal_point_s: 10  # [s] normal points the model is fitted on (0: per frame),
//                                     #   shorter when a camera would have fewer than 50
//     light_time: true                # model switches (default: as the scenario's
//     aberration: true                #   line_of_sight section, i.e. the truth's)
//     boost:                          # the boost-phase fit (estimate/boost_estimator.h), optional
//       tail_s: 3.0                   # [s] plume observations after the drop of its flux
//       kick_duration_s: 10.0         # [s] the generic pitch-over's duration (fixed)
//       max_step_s: 0.5               # [s] RK4 step of the powered-flight model
//       gravity_degree: 4             # zonal degree of its gravity (2..8)
//       robust_loss_sigma: 3.0        # Huber threshold [sigma], 0 = none
//       scale_covariance_by_residuals: true  # covariance x max(1, reduced chi2)
//       plume_offset_slope_sigma_m_per_km: 2 # prior 1-sigma of the plume centroid
//                                     #   offset's growth with height (0: held at 0)
//
// "vehicle" uses the vehicle the truth flew (dry mass, reference area and
// C_D table, with this seed's vehicle.cd_dispersion_log_sigma draw): the
// truth's own aerodynamics, an oracle for isolating other errors;
// "ballistic_coefficient" is what an observer would assume.
#pragma once

#include <optional>
#include <string>

#include "core/config_reader.h"
#include "estimate/boost_estimator.h"
#include "estimate/observation.h"
#include "estimate/trajectory_estimator.h"
#include "sim/ballistic_propagator.h"
#include "sim/scenario.h"

namespace irtrack::estimate {

struct EstimationConfig {
  double burnout_margin_s = 3.0;
  WindowOptions window;
  enum class Drag { kNone, kBallisticCoefficient, kVehicle };
  Drag drag = Drag::kNone;
  double ballistic_coefficient_kgpm2 = 0.0;
  int gravity_degree = 8;
  std::optional<bool> light_time;
  std::optional<bool> aberration;
  // The solver's options; the centroid errors are modelled as correlated
  // in time unless the file says error_model: white.
  EstimateOptions solver = [] {
    EstimateOptions o;
    o.error_model = EstimateOptions::ErrorModelKind::kGaussMarkov;
    return o;
  }();
  PaperMethodOptions paper;
  // The boost fit (its drag_log_sigma is the solver's: the same terminal
  // drag prior as the ballistic fit).
  BoostOptions boost;
};

// Parses `estimate:` (optional as a whole: defaults above, drag none).
EstimationConfig ParseEstimationConfig(const ConfigReader& root);

// The estimator's dynamics for a scenario and config.
sim::BallisticModel MakeDynamics(const EstimationConfig& config, const sim::Scenario& scenario);
sim::LosOptions MakeLosOptions(const EstimationConfig& config, const sim::Scenario& scenario);

}  // namespace irtrack::estimate
