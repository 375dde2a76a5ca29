// SPDX-License-Identifier: MIT
// Which detections the boost fit (estimate/boost_estimator.h) takes, and
// the plume share of each.
//
// Observations: per camera, the target track up to the drop of its flux
// + tail_s (SelectObservations), without the boost detections fainter than
// min_flux_fraction of the plume's plateau (the plume burning through the
// absorbing air). Each detection's plume share w (the part of its flux
// that is plume) places the model's centroid between body and plume.
// During boost w = 1 (the plume outshines any body). The fade starts where
// the flux leaves the plateau; after it w = F_plume(t) / F, F_plume the
// exponential fade fitted to the first second of fluxes after the drop and
// extrapolated, so a body that is bright after cut-off (paper.yaml, or one
// heated by the air after a low burn-out) pulls the tail-off centroids to
// itself as the plume fades, and its coast is fitted as the body's.
#pragma once

#include <vector>

#include "core/detection.h"
#include "estimate/boost_estimator.h"
#include "estimate/observation.h"
#include "sim/satellite_camera.h"

namespace irtrack::estimate {

// The observations (see above), each one's plume share, and, when
// `body_flux_e` is set, each camera's median flux 10-30 s after burn-out
// (0 for a body seen in fewer than ten frames; for the record only).
std::vector<Observation> SelectBoostObservations(const std::vector<Track>& tracks,
                                                 const std::vector<sim::SatelliteCamera>& cameras,
                                                 double burnout_time_s, const BoostOptions& options,
                                                 std::vector<double>* plume_share,
                                                 std::vector<double>* body_flux_e = nullptr);

}  // namespace irtrack::estimate
