// SPDX-License-Identifier: MIT
// The boost-phase estimator: the generic powered-flight model of
// estimate/boost_model.h fitted to the plume detections of two (or more)
// cameras, from first detection (above the atmosphere's burn-through
// altitude) to the end of the plume's tail-off after cut-off. It gives the
// launch point and time (extrapolated back to the ground through the model),
// the burn-out state, and the impact point from that state through the
// ballistic propagator with drag (estimate/impact.h), each with its
// covariance. No oracle: it reads the detections, the cameras, the
// detector's burn-out time and the generic priors of BoostPriors, never the
// vehicle that flew.
//
// Observations and their plume shares: estimate/boost_observations.h.
//
// Steps:
//  1. Triangulation of the plume track (estimate/initial_guess.h, 1 s
//     points). The generic nominal flight (the priors' means) is placed so
//     that it passes through the first point at its height, heading along
//     the points' ground track; a fit of the model to the triangulated
//     points (whitened by their covariances) refines the start, first with
//     only the pad, lift-off time and azimuth free, then with all.
//  2. Ceres Levenberg-Marquardt on the whitened pixel residuals (the
//     apparent projection of estimate/measurement_model.h), Huber loss in
//     sigmas, with the priors as residuals. BoostTrajectoryCache propagates
//     once per evaluation point (ceres::Jet for the 13 sensitivities).
//  3. Covariance: the inverse of the Fisher information of the same
//     residuals and priors at the estimate. With scale_covariance_by_residuals
//     each camera's centroid sigmas are first scaled by the robust spread of
//     its whitened residuals (when above 1: a saturated plume's centroid
//     errors are partly model error, which the detector's sigmas do not
//     know), and the covariance by the remaining reduced chi-square when it
//     exceeds 1. The Cramer-Rao bound of the same model and data is the
//     inverse without the chi-square factor (the white bound at the
//     estimate, with the scaled sigmas).
//  4. Burn-out state (body, ECEF, at the fitted cut-off) and its covariance
//     through the model's sensitivities; the impact from it with the
//     terminal drag and its ln(beta) prior (drag_log_sigma), as the
//     ballistic fit does.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/detection.h"
#include "estimate/boost_model.h"
#include "estimate/impact.h"
#include "estimate/initial_guess.h"
#include "estimate/observation.h"
#include "estimate/trajectory_estimator.h"
#include "sim/ballistic_propagator.h"
#include "sim/line_of_sight.h"
#include "sim/satellite_camera.h"

namespace irtrack::estimate {

// Gaussian priors on the physical parameters (sigma 0: none). The generic
// values (Generic()) span single-stage ballistic missiles of 300-3000 km
// range, not one vehicle; docs/accuracy.md lists them with their sources.
struct BoostPriors {
  BoostVector mean = BoostVector::Zero();
  BoostVector sigma = BoostVector::Zero();
  // The lift-off thrust acceleration a0 = ve / (t_m - t0) [m/s^2] (0: none).
  double initial_accel_mean_mps2 = 0.0;
  double initial_accel_sigma_mps2 = 0.0;
  static BoostPriors Generic();
};

struct BoostOptions {
  BoostModelConfig model;  // `reference` is set by the initialisation
  BoostPriors priors = BoostPriors::Generic();
  // Observations up to the drop of the flux + this [s] (the tail-off).
  // The fading plume's centroid is modelled by its flux share (above); the
  // coast after the cut-off is what times it from the kinematics, but past
  // ~1.5 s (flux below ~5 % of the plateau) the plume fit's centroids on a
  // body heated by the air are 0.03-0.3 px off. On 10 seeds of
  // paper_dark_body.yaml with min_flux_fraction 0.7 the median impact
  // error was 1.9 / 2.3 / 1.6 / 1.7 km with 0.6 / 1.5 / 2 / 3 s (with 0.1:
  // 9.4 / 8.5 / 44 / 95 km).
  double tail_s = 2.0;
  // [s] after burn-out: where the body's own flux is measured (the plume
  // share during boost).
  double body_flux_begin_s = 10.0;
  double body_flux_end_s = 30.0;
  // The tail's flux (plume fade + body glow, boost_observations.h) is
  // fitted from tail_skip_s after the cut-off (a frame straddling it holds
  // boost too) to tail_s + tail_fit_extra_s (the body's glow, past the tail
  // fitted); the detector's cut-off is used when within
  // max_cutoff_drop_gap_s of the camera's flux drop.
  double tail_skip_s = 0.06;
  double tail_fit_extra_s = 2.0;
  double max_cutoff_drop_gap_s = 0.5;
  // Boost detections fainter than this share of the plume's flux plateau
  // (the 5 s before the drop) are left out: the plume still burning
  // through the absorbing air, whose profile the shortening (PlumeSight)
  // models only to first order. On 10 seeds of paper_dark_body.yaml
  // (tail_s 1.2 s): 0.03 / 0.1 / 0.3 / 0.5 / 0.7 / 0.85 gave median launch
  // errors of 169 / 148 / 90 / 117 / 85 / 81 m, lift-off 8.9 / 6.6 / 4.8 /
  // 4.6 / 2.9 / 2.0 s, impact 2.6 / 2.5 / 2.8 / 2.3 / 1.9 / 1.8 km, burn-out
  // position 1832 / 1829 / 464 / 1241 / 440 / 488 m. 0.7: past the
  // burn-through (T = 0.5), ~25 km.
  double min_flux_fraction = 0.7;
  // Smallest 1-sigma of the burn-out time prior [s] (a detector that claims
  // less is not believed below this). The sub-frame cut-off's errors are
  // ~0.001-0.003 s (docs/plume.md); with 0.01 s the fit moved it by 0.02 s
  // on paper_dark_body.yaml seed 20260101, 57 m and 2 m/s at burn-out.
  double min_burnout_sigma_s = 0.003;
  // The first fit's burn-out prior [s], and how many combined sigmas its
  // cut-off may differ from the detector's before the detector's prior is
  // left out of the final fit.
  double release_burnout_sigma_s = 0.5;
  double release_burnout_z = 4.0;
  // A detector's burn-out with a 1-sigma at or below this [s] (timed inside
  // its frame, detect/burnout_subframe.h) is never released: on 10 seeds of
  // paper_dark_body.yaml releasing it took the median impact error from
  // 2.7 to 6.3 km (docs/boost.md).
  double trusted_burnout_sigma_s = 0.02;
  // The detector's plume axis (Detection::plume_axis_px) as a measurement
  // of the plume's length during boost: the model's axis is one e-folding
  // L = offset / lbar along -velocity, lbar the mean of the detector's
  // exponential profile cut at plume_axis_profile_lengths (its
  // PlumeFitOptions::profile_lengths); each camera's axis sigma the robust
  // spread of consecutive axes, at least plume_axis_min_sigma_px.
  bool plume_axis = true;
  double plume_axis_profile_lengths = 4.0;
  double plume_axis_min_sigma_px = 0.005;
  double robust_loss_sigma = 3.0;  // Huber threshold [sigma]; <= 0: none
  int max_iterations = 100;
  int min_observations_per_camera = 10;
  bool scale_covariance_by_residuals = true;
  // Scale the covariance by the residuals' correlation time too (the
  // generic model's misfit is correlated over seconds of track; the CRLB is
  // not scaled). Off: on paper_dark_body.yaml seed 20260101 (tau 19.6
  // samples) it took the burn-out NEES from 7245 to 365, but the lift-off
  // sigma from 1.7 to 7.3 s against an error of 2.4 s and the impact CEP50
  // x 4.4 against an impact error already inside it: the misfit is not
  // white noise in time but a model error along a few directions, which a
  // scalar does not place (docs/boost.md).
  bool scale_covariance_by_correlation = false;
  // ln(beta) of the terminal-phase drag: prior sigma for the impact (as the
  // ballistic fit's drag_log_sigma; 0: beta exact).
  double drag_log_sigma = 0.0;
  InitialGuessOptions initial;

  void Validate() const;
};

struct BoostSummary {
  bool converged = false;
  int iterations = 0;
  int num_observations = 0;
  std::vector<int> observations_per_camera;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double rms_residual_px = 0.0;    // per image axis
  double rms_normalized = 0.0;     // whitened, per axis
  double reduced_chi2 = 0.0;       // of the pixel and plume-axis residuals
  int num_plume_axes = 0;          // plume axes fitted (BoostOptions::plume_axis)
  double plume_axis_rms_normalized = 0.0;  // their whitened residuals, per component
  double covariance_scale = 1.0;   // applied to the covariance
  // Row-weighted mean integrated autocorrelation time of the whitened
  // residuals [samples] (BoostOptions::scale_covariance_by_correlation).
  double correlation_time_samples = 1.0;
  // Per camera: the factor on the detector's centroid sigmas (the robust
  // spread of the first fit's whitened residuals, when above 1).
  std::vector<double> camera_sigma_scale;
  double reciprocal_condition = 0.0;
  double solve_time_s = 0.0;
  std::string message;
  std::string burnout_note;  // set when the detector's burn-out was not used
  std::string failure;  // empty when usable
  bool IsUsable() const { return failure.empty(); }
};

struct BoostEstimate {
  BoostModelConfig model;          // with the reference used
  BoostVector parameters = BoostVector::Zero();  // physical (BoostParam order)
  BoostMatrix covariance = BoostMatrix::Zero();  // of the physical parameters
  BoostMatrix crlb = BoostMatrix::Zero();        // white bound at the estimate
  // Launch point (pad, height fixed) and its covariance east, north [m^2].
  sim::Geodetic launch;
  Eigen::Matrix2d launch_covariance_en = Eigen::Matrix2d::Zero();
  GroundEllipse launch_ellipse;
  double launch_time_s = 0.0;
  double launch_time_sigma_s = 0.0;
  double burnout_time_s = 0.0;
  double burnout_time_sigma_s = 0.0;
  // The body at cut-off, ECEF [m, m/s], and the covariance of (state,
  // ln beta of the terminal drag), 7x7; its 6x6 block is the state's.
  sim::Vector6<double> burnout_state = sim::Vector6<double>::Zero();
  Matrix7d burnout_covariance = Matrix7d::Zero();
  Matrix7d burnout_crlb = Matrix7d::Zero();
  ImpactPrediction impact;
  GroundEllipse crlb_impact_ellipse;
  BoostSummary summary;
  std::vector<Observation> observations;
  std::vector<PlumeSight> plume_share;          // per observation (share, depth)
  std::vector<Eigen::Vector2d> residuals_px;  // predicted - observed
  std::vector<double> body_flux_e;             // per camera [e-] (0: dark)
};

// Fits the model. Never throws for a numerical outcome (too few
// observations, one camera blind, no convergence): the summary's failure
// says why. `impact_dynamics` carries the terminal drag for the impact.
// `burnout_time_s` is the detector's (when the cameras saw the drop: the
// prior is one light time earlier, in the target's time like the model).
BoostEstimate EstimateBoost(const std::vector<Observation>& observations, const std::vector<PlumeSight>& plume_share,
                            const std::vector<sim::SatelliteCamera>& cameras, const sim::LosOptions& los,
                            const sim::BallisticModel& impact_dynamics, double burnout_time_s,
                            double burnout_sigma_s, const BoostOptions& options);

// The plume-centroid pixel of observation `o` for physical parameters phi
// (double; for tests and residual plots). False if the flight is invalid.
bool PredictBoostPixel(const BoostModelConfig& model, const BoostVector& phi,
                       const std::vector<sim::SatelliteCamera>& cameras, const sim::LosOptions& los,
                       const std::vector<Observation>& observations, const std::vector<PlumeSight>& plume_share,
                       std::vector<Eigen::Vector2d>* pixels);

}  // namespace irtrack::estimate
