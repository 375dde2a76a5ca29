// SPDX-License-Identifier: MIT
#include "estimate/estimation_config.h"

namespace irtrack::estimate {

EstimationConfig ParseEstimationConfig(const ConfigReader& root) {
  EstimationConfig c;
  const auto r = root.OptionalMap("estimate");
  if (!r) return c;
  c.burnout_margin_s = r->NumberOr("burnout_margin_s", 3.0, 0.0, 600.0);
  if (r->Has("window")) {
    try {
      c.window = WindowOptions::Parse(r->String("window"), "estimate.window");
    } catch (const ConfigError& e) {
      r->Fail("window", e.what());
    }
  }
  const std::string drag =
      r->ChoiceOr("drag_model", "none", {"none", "ballistic_coefficient", "vehicle"});
  if (drag == "ballistic_coefficient") {
    c.drag = EstimationConfig::Drag::kBallisticCoefficient;
    c.ballistic_coefficient_kgpm2 = r->Number("ballistic_coefficient_kgpm2", 1.0, 1e7);
  } else {
    // Allowed (and ignored) with the other models, so switching models
    // does not mean deleting the key.
    c.ballistic_coefficient_kgpm2 = r->NumberOr("ballistic_coefficient_kgpm2", 0.0, 0.0, 1e7);
    if (drag == "vehicle") c.drag = EstimationConfig::Drag::kVehicle;
  }
  c.solver.drag_log_sigma = r->NumberOr("ballistic_coefficient_log_sigma", 0.0, 0.0, 5.0);
  c.gravity_degree = static_cast<int>(r->IntegerOr("gravity_degree", 8, 2, 8));
  c.solver.robust_loss_sigma = r->NumberOr("robust_loss_sigma", 3.0, 0.0, 100.0);
  c.paper.polynomial_degree = static_cast<int>(r->IntegerOr("paper_polynomial_degree", 3, 1, 12));
  c.solver.error_model = r->ChoiceOr("error_model", "gauss_markov", {"white", "gauss_markov"}) == "white"
                             ? EstimateOptions::ErrorModelKind::kWhite
                             : EstimateOptions::ErrorModelKind::kGaussMarkov;
  c.solver.error_model_options.max_lag_s = r->NumberOr("error_model_max_lag_s", 30.0, 0.5, 3600.0);
  c.solver.error_model_options.normal_point_s = r->NumberOr("error_model_normal_point_s", ErrorModelOptions{}.normal_point_s, 0.0, 600.0);
  if (r->Has("light_time")) c.light_time = r->Bool("light_time");
  if (r->Has("aberration")) c.aberration = r->Bool("aberration");
  if (const auto b = r->OptionalMap("boost")) {
    c.boost.tail_s = b->NumberOr("tail_s", c.boost.tail_s, 0.0, 60.0);
    c.boost.tail_skip_s = b->NumberOr("tail_skip_s", c.boost.tail_skip_s, 0.0, 10.0);
    c.boost.tail_fit_extra_s = b->NumberOr("tail_fit_extra_s", c.boost.tail_fit_extra_s, 0.0, 60.0);
    c.boost.min_flux_fraction = b->NumberOr("min_flux_fraction", c.boost.min_flux_fraction, 0.0, 0.99);
    c.boost.release_burnout_z = b->NumberOr("release_burnout_z", c.boost.release_burnout_z, 0.0, 1e9);
    c.boost.trusted_burnout_sigma_s =
        b->NumberOr("trusted_burnout_sigma_s", c.boost.trusted_burnout_sigma_s, 0.0, 1e3);
    c.boost.plume_axis = b->BoolOr("plume_axis", c.boost.plume_axis);
    c.boost.scale_covariance_by_correlation =
        b->BoolOr("scale_covariance_by_correlation", c.boost.scale_covariance_by_correlation);
    c.boost.min_burnout_sigma_s = b->NumberOr("min_burnout_sigma_s", c.boost.min_burnout_sigma_s, 1e-6, 10.0);
    c.boost.model.kick_duration_s = b->NumberOr("kick_duration_s", c.boost.model.kick_duration_s, 0.5, 120.0);
    c.boost.model.max_step_s = b->NumberOr("max_step_s", c.boost.model.max_step_s, 0.01, 5.0);
    c.boost.model.gravity = sim::Wgs84Zonals(static_cast<int>(b->IntegerOr("gravity_degree", 4, 2, 8)));
    c.boost.robust_loss_sigma = b->NumberOr("robust_loss_sigma", c.boost.robust_loss_sigma, 0.0, 100.0);
    c.boost.priors.sigma[kPlumeOffsetSlope] = b->NumberOr(
        "plume_offset_slope_sigma_m_per_km", c.boost.priors.sigma[kPlumeOffsetSlope], 0.0, 1000.0);
    c.boost.priors.mean[kPlumeShortening] =
        b->NumberOr("plume_shortening_mean", c.boost.priors.mean[kPlumeShortening], -10.0, 10.0);
    c.boost.priors.sigma[kPlumeShortening] =
        b->NumberOr("plume_shortening_sigma", c.boost.priors.sigma[kPlumeShortening], 0.0, 100.0);
    c.boost.scale_covariance_by_residuals =
        b->BoolOr("scale_covariance_by_residuals", c.boost.scale_covariance_by_residuals);
    b->RejectUnknownKeys();
  }
  c.boost.drag_log_sigma = c.solver.drag_log_sigma;
  r->RejectUnknownKeys();
  return c;
}

sim::BallisticModel MakeDynamics(const EstimationConfig& config, const sim::Scenario& scenario) {
  sim::BallisticModel model;
  model.gravity = sim::Wgs84Zonals(config.gravity_degree);
  switch (config.drag) {
    case EstimationConfig::Drag::kNone: break;
    case EstimationConfig::Drag::kBallisticCoefficient:
      model.drag = sim::DragModel::FromBallisticCoefficient(config.ballistic_coefficient_kgpm2);
      break;
    case EstimationConfig::Drag::kVehicle: {
      const sim::VehicleConfig vehicle = sim::TruthVehicle(scenario);
      model.drag.enabled = true;
      model.drag.mass_kg = vehicle.DryMass();
      model.drag.reference_area_m2 = vehicle.reference_area_m2;
      model.drag.cd_mach = vehicle.cd_mach;
      model.drag.cd = vehicle.cd;
      break;
    }
  }
  return model;
}

sim::LosOptions MakeLosOptions(const EstimationConfig& config, const sim::Scenario& scenario) {
  sim::LosOptions los = scenario.line_of_sight;
  if (config.light_time) los.light_time = *config.light_time;
  if (config.aberration) los.aberration = *config.aberration;
  return los;
}

}  // namespace irtrack::estimate
