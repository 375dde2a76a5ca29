// SPDX-License-Identifier: MIT
// The estimated trajectory and ground ellipses in the files other tools
// read (issue 22; docs/formats.md describes each):
//   estimate_trajectory.csv  t_s, utc, ECEF state, geodetic position, and
//                            1-sigma position (ECEF axes and east/north/up)
//   estimate_trajectory.oem  the same as a CCSDS Orbit Ephemeris Message
//                            (KVN, CCSDS_OEM_VERS = 2.0, REF_FRAME = ITRF,
//                            TIME_SYSTEM = UTC, km and km/s) with a
//                            covariance block per epoch: Orekit and GMAT read it
//   estimate_impact.geojson  the predicted impact (and, for the boost fit,
//                            launch) point with its 50 % and 90 % ellipses
//                            (RFC 7946: WGS84 lon/lat, exterior rings
//                            counter-clockwise)
//   estimate_impact.kml      the same for Google Earth and GIS tools
//
// The trajectory is the fitted state propagated from its epoch to the
// predicted impact with the estimator's own dynamics (the terminal drag
// scaled by exp(q)); each sample's covariance is J P J^T with J the 6x7
// sensitivity of the state to (state at epoch, q) and P the fit's 7x7
// covariance, so the consider (pose) term is included.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/utc_time.h"
#include "estimate/estimation_run.h"
#include "sim/ballistic_propagator.h"
#include "sim/earth.h"

namespace irtrack::estimate {

struct TrajectorySample {
  double t_s = 0.0;                                  // [s] since the scenario epoch
  sim::Vector6<double> state = sim::Vector6<double>::Zero();  // ECEF [m, m/s]
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  // [m^2, m^2/s, m^2/s^2]
};

// Samples at epoch_s + k step_s up to end_s, and at end_s itself.
std::vector<TrajectorySample> SampleTrajectory(const sim::BallisticModel& model, double epoch_s,
                                               const sim::Vector6<double>& state, double log_drag_factor,
                                               const Eigen::Matrix<double, 7, 7>& covariance, double end_s,
                                               double step_s);
// A usable ballistic estimate from its epoch to its predicted impact.
std::vector<TrajectorySample> SampleEstimatedTrajectory(const EstimationResult& result, double step_s = 1.0);

// `epoch` is the scenario's epoch_utc (t_s = 0).
std::string TrajectoryCsv(const std::vector<TrajectorySample>& samples, const UtcTime& epoch);

struct OemHeader {
  std::string object_name;  // the scenario's name
  std::string object_id;    // e.g. "<name>/subpixel"
  std::string comment;      // one COMMENT line (optional)
};
// CREATION_DATE is the time of writing, or SOURCE_DATE_EPOCH's when that
// variable is set (reproducible files).
std::string OemText(const std::vector<TrajectorySample>& samples, const UtcTime& epoch, const OemHeader& header);

// A point on the ground with the covariance of its east/north position.
struct GroundRegion {
  std::string name;         // "impact" or "launch"
  sim::Geodetic centre;
  Eigen::Matrix2d covariance_en = Eigen::Matrix2d::Zero();  // [m^2]
  double t_s = 0.0;         // [s] of the event
  double sigma_t_s = 0.0;   // [s]
};
// The ellipse of `probability` (chi-square, 2 dof) as lat/lon vertices in
// degrees, counter-clockwise seen from above, closed (first == last).
std::vector<Eigen::Vector2d> EllipseRing(const GroundRegion& region, double probability, int vertices = 72);
std::string RegionsGeoJson(const std::vector<GroundRegion>& regions, const UtcTime& epoch, const std::string& title);
std::string RegionsKml(const std::vector<GroundRegion>& regions, const UtcTime& epoch, const std::string& title);

// The impact region of a usable estimate.
GroundRegion ImpactRegion(const ImpactPrediction& impact);

}  // namespace irtrack::estimate
