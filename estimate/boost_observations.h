// SPDX-License-Identifier: MIT
// Which detections the boost fit (estimate/boost_estimator.h) takes, and
// the plume share of each.
//
// Observations: per camera, the target track up to the drop of its flux
// + tail_s (SelectObservations), without the boost detections fainter than
// min_flux_fraction of the plume's plateau (the plume burning through the
// absorbing air). Each detection's plume share w (the part of its flux
// that is plume) places the model's centroid between body and plume.
// During boost w = 1 (the plume outshines the body) and the plume is seen
// through the air's optical depth tau = -ln(F / F_plateau) (its flux over the
// plateau of the 5 s before the drop), which shortens its centroid's offset
// (boost_model.h). After the cut-off (the detector's, timed inside its
// frame, where it agrees with the camera's drop) the tail's flux is fitted
// as a fading plume plus the body's own glow, A e^-t/tau + D e^-d t, and
// w = plume / (plume + body), so a body that is bright after cut-off
// (paper.yaml, or one heated by the air after a low burn-out) pulls the
// tail-off centroids to itself as the plume fades, and its coast is fitted
// as the body's.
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
                                                 std::vector<PlumeSight>* plume_share,
                                                 std::vector<double>* body_flux_e = nullptr);

}  // namespace irtrack::estimate
