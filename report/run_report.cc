// SPDX-License-Identifier: MIT
#include "report/run_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>

#include "estimate/estimation_config.h"
#include "estimate/impact.h"
#include "report/html.h"
#include "sim/earth.h"

namespace irtrack::report {
namespace {

Color MethodColor(const std::string& method) { return method == "paper" ? Color::kOrange : Color::kBlue; }
std::string MethodTitle(const std::string& method) {
  return method == "paper" ? "paper method" : method == "subpixel" ? "subpixel method" : method;
}
std::string EstimateFile(const MethodData& m) { return m.estimate_path.filename().string(); }

std::string Fmt(double v, int digits = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// What each method's estimate gives along its flight: the propagated states
// (at the truth's sample times) and, last, its predicted impact point.
struct MethodTrack {
  const MethodData* method = nullptr;
  PropagatedEstimate propagated;
  std::vector<double> t_s, lat_deg, lon_deg, alt_km, ground_range_km, speed_mps;
};

double GroundRangeKm(const TruthEvent& launch, double lat_deg, double lon_deg) {
  return sim::GeodesicInverse(sim::GeodeticFromDegrees(launch.lat_deg, launch.lon_deg, 0.0),
                              sim::GeodeticFromDegrees(lat_deg, lon_deg, 0.0))
             .distance_m /
         1e3;
}

std::vector<MethodTrack> MethodTracks(const RunData& run) {
  const sim::BallisticModel dynamics = estimate::MakeDynamics(run.scenario.estimate, run.scenario.sim);
  std::vector<MethodTrack> out;
  for (const MethodData& m : run.methods) {
    MethodTrack track;
    track.method = &m;
    if (!m.estimate.usable || !m.impact) {
      out.push_back(std::move(track));
      continue;
    }
    const double end_s = std::min(run.events.impact.t_s, m.impact->time_s);
    track.propagated = PropagateEstimate(m.estimate, dynamics, run.truth, end_s);
    auto add = [&](double t, const sim::Vector6<double>& x) {
      const sim::Geodetic g = sim::GeodeticFromEcef(x.head<3>());
      const double lat = g.latitude_rad * 180.0 / std::numbers::pi, lon = g.longitude_rad * 180.0 / std::numbers::pi;
      track.t_s.push_back(t);
      track.lat_deg.push_back(lat);
      track.lon_deg.push_back(lon);
      track.alt_km.push_back(g.height_m / 1e3);
      track.ground_range_km.push_back(GroundRangeKm(run.events.launch, lat, lon));
      track.speed_mps.push_back(x.tail<3>().norm());
    };
    for (size_t i = 0; i < track.propagated.t_s.size(); ++i) add(track.propagated.t_s[i], track.propagated.state_ecef[i]);
    if (m.impact->time_s > end_s) add(m.impact->time_s, PropagateToTime(m.estimate, dynamics, m.impact->time_s));
    out.push_back(std::move(track));
  }
  return out;
}

Plot BasePlot(const ReportOptions& o, std::string title, std::string x_label, std::string y_label) {
  Plot p;
  p.title = std::move(title);
  p.x_label = std::move(x_label);
  p.y_label = std::move(y_label);
  p.width_px = o.plot_width_px;
  p.height_px = o.plot_height_px;
  return p;
}

Series Line(std::string label, std::vector<double> x, std::vector<double> y, Color c, Mark m = Mark::kLine,
            double width = 2.0) {
  Series s;
  s.label = std::move(label);
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = c;
  s.mark = m;
  s.width = width;
  return s;
}

void TrajectoryFigures(const RunData& run, const std::vector<MethodTrack>& tracks, const ReportOptions& o,
                       std::vector<ReportFigure>* out) {
  std::vector<double> range, alt, lat, lon, t, speed;
  for (const TruthSample& s : run.truth) {
    range.push_back(GroundRangeKm(run.events.launch, s.lat_deg, s.lon_deg));
    alt.push_back(s.alt_m / 1e3);
    lat.push_back(s.lat_deg);
    lon.push_back(s.lon_deg);
    t.push_back(s.t_s);
    speed.push_back(s.state_ecef.tail<3>().norm());
  }
  const std::string section = "Trajectory (the paper's Figs. 6 and 7)";
  {
    Plot p = BasePlot(o, "Altitude against ground range", "ground range from launch [km]", "altitude [km]");
    p.legend = LegendPosition::kBottom;  // under the arc
    p.series.push_back(Line("truth (trajectory.csv)", range, alt, Color::kBlack, Mark::kLine, 3.0));
    for (const MethodTrack& m : tracks) {
      if (m.t_s.empty()) continue;
      p.series.push_back(Line(MethodTitle(m.method->method) + " estimate (" + EstimateFile(*m.method) + ")",
                              m.ground_range_km, m.alt_km, MethodColor(m.method->method), Mark::kDashed));
    }
    const TruthEvent& b = run.events.burnout;
    p.series.push_back(Line("true burn-out (events.yaml)", {GroundRangeKm(run.events.launch, b.lat_deg, b.lon_deg)},
                            {b.alt_m / 1e3}, Color::kRed, Mark::kCircles));
    out->push_back({section, "altitude against ground range, truth and estimates",
                    "Geodetic trajectory: WGS84 height against the geodesic distance of the sub-point from the "
                    "launch site. Estimates are their epoch state propagated with the estimator's dynamics.",
                    std::move(p)});
  }
  {
    Plot p = BasePlot(o, "Ground track", "longitude [deg]", "latitude [deg]");
    p.legend = LegendPosition::kBottomRight;
    p.series.push_back(Line("truth (trajectory.csv)", lon, lat, Color::kBlack, Mark::kLine, 3.0));
    for (const MethodTrack& m : tracks) {
      if (m.t_s.empty()) continue;
      p.series.push_back(Line(MethodTitle(m.method->method) + " estimate", m.lon_deg, m.lat_deg,
                              MethodColor(m.method->method), Mark::kDashed));
    }
    p.series.push_back(Line("launch (events.yaml)", {run.events.launch.lon_deg}, {run.events.launch.lat_deg},
                            Color::kGreen, Mark::kCircles));
    p.series.push_back(Line("true impact (events.yaml)", {run.events.impact.lon_deg}, {run.events.impact.lat_deg},
                            Color::kRed, Mark::kCrosses));
    out->push_back({section, "ground track, latitude against longitude",
                    "Ground track of the sub-point (geodetic latitude and longitude, WGS84).", std::move(p)});
  }
  {
    Plot p = BasePlot(o, "Velocity profile", "time since launch [s]", "speed in ECEF [m/s]");
    p.series.push_back(Line("truth (trajectory.csv)", t, speed, Color::kBlack, Mark::kLine, 3.0));
    for (const MethodTrack& m : tracks) {
      if (m.t_s.empty()) continue;
      p.series.push_back(Line(MethodTitle(m.method->method) + " estimate", m.t_s, m.speed_mps,
                              MethodColor(m.method->method), Mark::kDashed));
    }
    p.vertical_lines.push_back({"true burn-out (events.yaml)", run.events.burnout.t_s, Color::kRed, Mark::kDotted});
    if (!run.methods.empty()) {
      const estimate::StoredEstimate& e = run.methods.front().estimate;
      p.vertical_lines.push_back({"estimate epoch (" + EstimateFile(run.methods.front()) + ")", e.epoch_s,
                                  Color::kGray, Mark::kDashed});
    }
    out->push_back({section, "speed against time, truth and estimates",
                    "Speed relative to the rotating Earth. The estimates start at their epoch (detected burn-out "
                    "plus margin) and end at their predicted impact.",
                    std::move(p)});
  }
}

void CameraFigures(const RunData& run, const ReportOptions& o, std::vector<ReportFigure>* out) {
  const std::string section = "The target in each camera's image (the paper's Fig. 8)";
  for (const CameraData& cam : run.camera_data) {
    std::vector<double> tu, tv;
    std::map<long long, Eigen::Vector2d> truth_at_frame;
    for (const ApparentPoint& p : cam.truth_track) {
      if (!p.visible || !p.pixel.allFinite()) {
        tu.push_back(std::nan(""));
        tv.push_back(std::nan(""));
        continue;
      }
      tu.push_back(p.pixel.x());
      tv.push_back(p.pixel.y());
      truth_at_frame[p.frame] = p.pixel;
    }
    {
      Plot p = BasePlot(o, "Camera " + cam.id + ": image track", "u (image column) [px]", "v (image row) [px]");
      p.equal_aspect = true;
      p.invert_y = true;
      p.legend = LegendPosition::kBottomRight;
      // The view is the true track's (detections elsewhere, e.g. clutter,
      // are clipped), at least 40 px wide.
      double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
      for (const auto& [frame, px] : truth_at_frame) {
        u0 = std::min(u0, px.x());
        u1 = std::max(u1, px.x());
        v0 = std::min(v0, px.y());
        v1 = std::max(v1, px.y());
      }
      if (u0 <= u1) {
        const double pad_u = std::max(20.0, 0.06 * (u1 - u0)), pad_v = std::max(20.0, 0.06 * (v1 - v0));
        p.x_range = Range{u0 - pad_u, u1 + pad_u};
        p.y_range = Range{v0 - pad_v, v1 + pad_v};
      }
      if (cam.has_detections) {
        std::vector<double> du, dv;
        for (const DetectedPoint& d : cam.detections) {
          du.push_back(d.pixel.x());
          dv.push_back(d.pixel.y());
        }
        Series s = Line("all detections (detections.csv)", du, dv, Color::kGray, Mark::kPoints);
        s.symbol_scale = 0.8;
        p.series.push_back(std::move(s));
      }
      p.series.push_back(Line("true apparent track (track.csv)", tu, tv, Color::kBlack, Mark::kLine, 3.0));
      if (cam.has_tracks) {
        std::vector<double> du, dv;
        for (const DetectedPoint& d : cam.tracked) {
          du.push_back(d.pixel.x());
          dv.push_back(d.pixel.y());
        }
        p.series.push_back(Line("tracked detections (tracks.csv)", du, dv, Color::kCyan, Mark::kPoints));
      }
      out->push_back({section, "image track of camera " + cam.id,
                      "Camera " + cam.id + " (" + std::to_string(cam.width_px) + " x " +
                          std::to_string(cam.height_px) +
                          " px): the detector's centroids over the true apparent track (light time and aberration "
                          "included), in pixel coordinates; rows grow downwards as in the image.",
                      std::move(p)});
    }
    if (cam.has_tracks) {
      Plot p = BasePlot(o, "Camera " + cam.id + ": tracked centroid minus true apparent position",
                        "time since launch [s]", "centroid - truth [px]");
      std::vector<double> t, du, dv;
      for (const DetectedPoint& d : cam.tracked) {
        const auto it = truth_at_frame.find(d.frame);
        if (it == truth_at_frame.end()) continue;
        const Eigen::Vector2d diff = d.pixel - it->second;
        if (!(diff.norm() <= o.match_gate_px)) continue;
        t.push_back(d.t_s);
        du.push_back(diff.x());
        dv.push_back(diff.y());
      }
      p.vertical_lines.push_back({"true burn-out (events.yaml)", run.events.burnout.t_s, Color::kRed, Mark::kDotted});
      p.series.push_back(Line("u (column)", t, du, Color::kBlue, Mark::kPoints));
      p.series.push_back(Line("v (row)", t, dv, Color::kOrange, Mark::kPoints));
      out->push_back({section, "centroid minus truth of camera " + cam.id,
                      "Camera " + cam.id + ": each tracked centroid minus the true apparent position of its frame, "
                          "for the " + std::to_string(t.size()) + " centroids within " + Fmt(o.match_gate_px) +
                          " px of the truth (the others belong to another object, e.g. the plume).",
                      std::move(p)});
    }
  }
}

void ErrorFigures(const std::vector<MethodTrack>& tracks, const ReportOptions& o, std::vector<ReportFigure>* out) {
  const char* axes[3] = {"x", "y", "z"};
  const Color colors[3] = {Color::kBlue, Color::kOrange, Color::kGreen};
  for (const MethodTrack& m : tracks) {
    const PropagatedEstimate& pe = m.propagated;
    if (pe.t_s.empty()) continue;
    const std::string section = "Estimate errors, " + MethodTitle(m.method->method) + " (the paper's Figs. 9 and 10)";
    for (int kind = 0; kind < 2; ++kind) {
      const bool position = kind == 0;
      Plot p = BasePlot(o,
                        std::string(position ? "Position" : "Velocity") + " error, " + MethodTitle(m.method->method),
                        "time since launch [s]", position ? "estimate - truth, ECEF [m]" : "estimate - truth, ECEF [m/s]");
      p.legend = LegendPosition::kOutsideRight;
      p.width_px = o.plot_width_px * 6 / 5;
      for (int a = 0; a < 3; ++a) {
        Band b;
        b.color = colors[a];
        b.alpha = 0.15;
        std::vector<double> err;
        for (size_t i = 0; i < pe.t_s.size(); ++i) {
          const double e = position ? pe.position_error_m[i][a] : pe.velocity_error_mps[i][a];
          const double s = position ? pe.position_sigma_m[i][a] : pe.velocity_sigma_mps[i][a];
          b.x.push_back(pe.t_s[i]);
          b.lo.push_back(-3.0 * s);
          b.hi.push_back(3.0 * s);
          err.push_back(e);
        }
        p.bands.push_back(std::move(b));
        p.series.push_back(Line(std::string(axes[a]) + "_e error", pe.t_s, err, colors[a]));
      }
      // The scale is the fit window's: beyond it, in the terminal phase,
      // the drag's uncertainty makes error and sigma grow by orders of
      // magnitude and leave the plot.
      double reach = 0.0;
      for (size_t i = 0; i < pe.t_s.size(); ++i) {
        if (pe.t_s[i] > m.method->estimate.window_end_s) break;
        const Eigen::Vector3d e = position ? pe.position_error_m[i] : pe.velocity_error_mps[i];
        const Eigen::Vector3d s = position ? pe.position_sigma_m[i] : pe.velocity_sigma_mps[i];
        reach = std::max({reach, e.cwiseAbs().maxCoeff(), 3.0 * s.maxCoeff()});
      }
      if (reach > 0.0) p.y_range = Range{-1.15 * reach, 1.15 * reach};
      Band legend_only;  // one legend entry for the three shaded bands
      legend_only.label = "±3σ (shaded, per colour)";
      legend_only.color = Color::kGray;
      p.bands.insert(p.bands.begin(), legend_only);
      p.vertical_lines.push_back({"end of the fit window", m.method->estimate.window_end_s, Color::kGray, Mark::kDashed});
      out->push_back(
          {section, std::string(position ? "position" : "velocity") + " error against time",
           std::string(position ? "Position" : "Velocity") + " error of the " + MethodTitle(m.method->method) +
               " estimate (" + EstimateFile(*m.method) + ": epoch " + Fmt(m.method->estimate.epoch_s) +
               " s, window " + Fmt(m.method->estimate.window_begin_s) + " to " +
               Fmt(m.method->estimate.window_end_s) +
               " s) propagated with the estimator's dynamics and compared with trajectory.csv; shaded: ±3σ of "
               "each component from its 7x7 covariance (state and ln drag factor) carried along. The y axis "
               "spans the fit window; after it the terminal phase's drag uncertainty leaves the scale.",
           std::move(p)});
    }
  }
}

void ImpactFigure(const RunData& run, const std::vector<MethodTrack>& tracks, const ReportOptions& o,
                  std::vector<ReportFigure>* out) {
  const sim::Geodetic origin = sim::GeodeticFromDegrees(run.events.impact.lat_deg, run.events.impact.lon_deg, 0.0);
  auto offset_km = [&](double lat, double lon) -> Eigen::Vector2d {
    return estimate::EastNorthOffset(origin, sim::EcefFromGeodetic(sim::GeodeticFromDegrees(lat, lon, 0.0))) / 1e3;
  };
  // The view: about the middle of the true and predicted points, wide
  // enough for every 90 % ellipse.
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  int points = 1;
  for (const MethodData& m : run.methods) {
    if (!m.impact) continue;
    centre += offset_km(m.impact->lat_deg, m.impact->lon_deg);
    ++points;
  }
  if (points == 1) return;  // no usable estimate
  centre /= points;
  double reach_km = centre.norm();
  for (const MethodData& m : run.methods) {
    if (!m.impact) continue;
    reach_km = std::max(reach_km, (offset_km(m.impact->lat_deg, m.impact->lon_deg) - centre).norm() + m.impact->a90_km);
  }
  const double half_km = o.impact_view_scale * reach_km;
  // Metres when the view is under 2 km across.
  const bool metres = half_km < 1.0;
  const double unit = metres ? 1e3 : 1.0;
  const std::string unit_name = metres ? "m" : "km";
  Plot p = BasePlot(o, "Ground near impact", "east of the true impact [" + unit_name + "]",
                    "north of the true impact [" + unit_name + "]");
  p.equal_aspect = true;
  p.legend = LegendPosition::kOutsideRight;
  p.width_px = o.plot_width_px * 6 / 5;
  p.x_range = Range{(centre.x() - half_km) * unit, (centre.x() + half_km) * unit};
  p.y_range = Range{(centre.y() - half_km) * unit, (centre.y() + half_km) * unit};
  {
    std::vector<double> e, n;
    for (const TruthSample& s : run.truth) {
      const Eigen::Vector2d d = offset_km(s.lat_deg, s.lon_deg);
      if ((d - centre).norm() > 20.0 * half_km) continue;
      e.push_back(d.x() * unit);
      n.push_back(d.y() * unit);
    }
    p.series.push_back(Line("true ground track", e, n, Color::kBlack, Mark::kLine, 2.0));
  }
  const double k50 = std::sqrt(estimate::ChiSquareQuantile(2.0, 0.5));
  std::string caption = "Ground near impact in the local east/north plane of the true impact (events.yaml).";
  for (const MethodTrack& t : tracks) {
    const MethodData& m = *t.method;
    if (!m.impact) continue;
    const Color c = MethodColor(m.method);
    std::vector<double> e, n;
    for (size_t i = 0; i < t.lat_deg.size(); ++i) {
      const Eigen::Vector2d d = offset_km(t.lat_deg[i], t.lon_deg[i]);
      if ((d - centre).norm() > 20.0 * half_km) continue;
      e.push_back(d.x() * unit);
      n.push_back(d.y() * unit);
    }
    p.series.push_back(Line(m.method + ": predicted ground track", e, n, c, Mark::kDotted, 1.5));
    const Eigen::Vector2d at = offset_km(m.impact->lat_deg, m.impact->lon_deg) * unit;
    std::vector<double> ee, en;
    EllipsePoints(at.x(), at.y(), k50 * m.impact->a_km * unit, k50 * m.impact->b_km * unit, m.impact->azimuth_deg, 120,
                  &ee, &en);
    p.series.push_back(Line(m.method + ": 50 % ellipse", ee, en, c, Mark::kDashed, 1.5));
    EllipsePoints(at.x(), at.y(), m.impact->a90_km * unit, m.impact->b90_km * unit, m.impact->azimuth_deg, 120, &ee,
                  &en);
    p.series.push_back(Line(m.method + ": 90 % ellipse", ee, en, c, Mark::kLine, 2.0));
    Series pt = Line(m.method + ": predicted impact", {at.x()}, {at.y()}, c,
                     Mark::kCircles);
    pt.symbol_scale = 1.3;
    p.series.push_back(std::move(pt));
    caption += " " + MethodTitle(m.method) + " (" + EstimateFile(m) + "): predicted " + Fmt(m.impact->lat_deg, 9) + ", " +
               Fmt(m.impact->lon_deg, 9) + " deg, 90 % ellipse " + Fmt(m.impact->a90_km * unit, 4) + " x " +
               Fmt(m.impact->b90_km * unit, 4) + " " + unit_name + " at azimuth " + Fmt(m.impact->azimuth_deg, 4) +
               " deg";
    if (m.report && m.report->usable) caption += ", miss " + Fmt(m.report->impact_error_km, 4) + " km (report)";
    caption += ".";
  }
  Series truth_point = Line("true impact (events.yaml)", {0.0}, {0.0}, Color::kRed, Mark::kCrosses);
  truth_point.symbol_scale = 1.5;
  p.series.push_back(std::move(truth_point));
  caption += " The 50 % ellipse is the 1-sigma ellipse of estimate.yaml scaled by sqrt(chi2_2(0.5)); the 90 % "
             "ellipse is estimate.yaml's ellipse90.";
  out->push_back({"Impact", "ground near impact with the true and predicted points and their ellipses", caption,
                  std::move(p)});
}

// The boost fit on a map of the region (latitude/longitude grid: the true
// ground track, the true and estimated launch and impact points, the 90 %
// impact ellipse), and the launch point up close (east/north of the true
// pad, with the 50 % and 90 % launch ellipses).
void BoostFigures(const RunData& run, const ReportOptions& o, std::vector<ReportFigure>* out) {
  if (!run.boost || !run.boost->usable) return;
  const StoredBoost& b = *run.boost;
  const double k90 = std::sqrt(estimate::ChiSquareQuantile(2.0, 0.9));
  const double k50 = std::sqrt(estimate::ChiSquareQuantile(2.0, 0.5));
  // East/north [km] to degrees about a point (local tangent plane).
  auto to_degrees = [](double lat_deg, const std::vector<double>& e_km, const std::vector<double>& n_km,
                       double lat0_deg, double lon0_deg, std::vector<double>* lon, std::vector<double>* lat) {
    const double m_per_deg = 111.32;  // [km/deg] of latitude (mean; the ellipse is small)
    lon->clear();
    lat->clear();
    for (size_t i = 0; i < e_km.size(); ++i) {
      lat->push_back(lat0_deg + n_km[i] / m_per_deg);
      lon->push_back(lon0_deg + e_km[i] / (m_per_deg * std::cos(lat_deg * std::numbers::pi / 180.0)));
    }
  };
  {
    Plot p = BasePlot(o, "Boost fit: launch and impact", "longitude [deg]", "latitude [deg]");
    p.legend = LegendPosition::kOutsideRight;
    p.width_px = o.plot_width_px * 6 / 5;
    std::vector<double> lon, lat;
    for (const TruthSample& s : run.truth) {
      lon.push_back(s.lon_deg);
      lat.push_back(s.lat_deg);
    }
    p.series.push_back(Line("true ground track", lon, lat, Color::kBlack, Mark::kLine, 2.0));
    Series pad = Line("true launch", {run.events.launch.lon_deg}, {run.events.launch.lat_deg}, Color::kRed,
                      Mark::kCrosses);
    pad.symbol_scale = 1.5;
    p.series.push_back(pad);
    Series impact = Line("true impact", {run.events.impact.lon_deg}, {run.events.impact.lat_deg}, Color::kRed,
                         Mark::kCrosses);
    impact.symbol_scale = 1.5;
    p.series.push_back(impact);
    Series launch = Line("boost: launch point", {b.launch_lon_deg}, {b.launch_lat_deg}, Color::kGreen,
                         Mark::kCircles);
    p.series.push_back(launch);
    std::string caption = "The boost fit (estimate_boost.yaml) on a latitude/longitude grid: launch point " +
                          Fmt(b.launch_lat_deg, 8) + ", " + Fmt(b.launch_lon_deg, 8) + " deg at t = " +
                          Fmt(b.launch_time_s, 5) + " s";
    if (b.has_impact) {
      std::vector<double> e, n;
      EllipsePoints(0.0, 0.0, k90 * b.impact_a_km, k90 * b.impact_b_km, b.impact_azimuth_deg, 120, &e, &n);
      to_degrees(b.impact_lat_deg, e, n, b.impact_lat_deg, b.impact_lon_deg, &lon, &lat);
      p.series.push_back(Line("boost: 90 % impact ellipse", lon, lat, Color::kGreen, Mark::kLine, 2.0));
      p.series.push_back(Line("boost: predicted impact", {b.impact_lon_deg}, {b.impact_lat_deg}, Color::kGreen,
                              Mark::kCircles));
      caption += "; impact " + Fmt(b.impact_lat_deg, 8) + ", " + Fmt(b.impact_lon_deg, 8) + " deg, CEP50 " +
                 Fmt(b.impact_cep50_km, 4) + " km";
    }
    caption += ". The true points come from truth/events.yaml.";
    out->push_back({"Boost phase", "map of the true ground track with the boost fit's launch and impact points",
                    caption, std::move(p)});
  }
  {
    const sim::Geodetic origin =
        sim::GeodeticFromDegrees(run.events.launch.lat_deg, run.events.launch.lon_deg, 0.0);
    const Eigen::Vector2d at =
        estimate::EastNorthOffset(origin, sim::EcefFromGeodetic(sim::GeodeticFromDegrees(b.launch_lat_deg,
                                                                                          b.launch_lon_deg, 0.0)));
    const double half_m = std::max({1.3 * (at.norm() + 1e3 * k90 * b.launch_a_km), 100.0});
    Plot p = BasePlot(o, "Boost fit: launch point", "east of the true pad [m]", "north of the true pad [m]");
    p.equal_aspect = true;
    p.legend = LegendPosition::kOutsideRight;
    p.x_range = Range{-half_m, half_m};
    p.y_range = Range{-half_m, half_m};
    std::vector<double> e, n;
    EllipsePoints(at.x(), at.y(), 1e3 * k50 * b.launch_a_km, 1e3 * k50 * b.launch_b_km, b.launch_azimuth_deg, 120, &e,
                  &n);
    p.series.push_back(Line("50 % ellipse", e, n, Color::kGreen, Mark::kDashed, 1.5));
    EllipsePoints(at.x(), at.y(), 1e3 * k90 * b.launch_a_km, 1e3 * k90 * b.launch_b_km, b.launch_azimuth_deg, 120, &e,
                  &n);
    p.series.push_back(Line("90 % ellipse", e, n, Color::kGreen, Mark::kLine, 2.0));
    p.series.push_back(Line("estimated pad", {at.x()}, {at.y()}, Color::kGreen, Mark::kCircles));
    Series truth = Line("true pad", {0.0}, {0.0}, Color::kRed, Mark::kCrosses);
    truth.symbol_scale = 1.5;
    p.series.push_back(truth);
    out->push_back({"Boost phase", "the estimated launch point and its ellipses about the true pad",
                    "The launch point of the boost fit, " + Fmt(at.norm(), 4) + " m from the true pad, with its 50 % "
                    "and 90 % ellipses (estimate_boost.yaml's launch ellipse scaled by sqrt(chi2_2(p))).",
                    std::move(p)});
  }
}

Table EstimateTable(const RunData& run) {
  Table t;
  t.caption = "The estimates (estimate.yaml, estimate_paper.yaml)";
  t.header = {"quantity"};
  for (const MethodData& m : run.methods) t.header.push_back(MethodTitle(m.method) + " (" + EstimateFile(m) + ")");
  auto row = [&](const std::string& name, auto value) {
    std::vector<std::string> r = {name};
    for (const MethodData& m : run.methods) r.push_back(value(m));
    t.rows.push_back(std::move(r));
  };
  auto impact = [](const MethodData& m, auto f) { return m.impact ? f(*m.impact) : std::string("-"); };
  row("usable", [](const MethodData& m) { return m.estimate.usable ? std::string("yes") : "no: " + m.estimate.failure; });
  row("window", [](const MethodData& m) { return m.estimate.window; });
  row("window [s]", [](const MethodData& m) {
    return Fmt(m.estimate.window_begin_s) + " to " + Fmt(m.estimate.window_end_s);
  });
  row("epoch [s]", [](const MethodData& m) { return Fmt(m.estimate.epoch_s); });
  row("detected burn-out [s]", [](const MethodData& m) {
    return Fmt(m.estimate.burnout.t_s) + " ± " + Fmt(m.estimate.burnout.sigma_s, 3);
  });
  row("observations", [](const MethodData& m) { return std::to_string(m.estimate.num_observations); });
  row("rms residual [px]", [](const MethodData& m) { return Fmt(m.estimate.rms_residual_px, 4); });
  row("predicted impact time [s]", [&](const MethodData& m) { return impact(m, [](const StoredImpact& i) { return Fmt(i.time_s); }); });
  row("predicted impact lat, lon [deg]", [&](const MethodData& m) {
    return impact(m, [](const StoredImpact& i) { return Fmt(i.lat_deg, 9) + ", " + Fmt(i.lon_deg, 9); });
  });
  row("1-sigma ellipse a, b [km], azimuth [deg]", [&](const MethodData& m) {
    return impact(m, [](const StoredImpact& i) {
      return Fmt(i.a_km, 4) + ", " + Fmt(i.b_km, 4) + ", " + Fmt(i.azimuth_deg, 4);
    });
  });
  row("CEP50 / CEP90 [km]", [&](const MethodData& m) {
    return impact(m, [](const StoredImpact& i) { return Fmt(i.cep50_km, 4) + " / " + Fmt(i.cep90_km, 4); });
  });
  row("impact error [km] (report)", [](const MethodData& m) {
    return m.report && m.report->usable ? Fmt(m.report->impact_error_km, 4) : std::string("-");
  });
  return t;
}

}  // namespace

void AppendFigures(const std::vector<ReportFigure>& figures, HtmlPage* page) {
  std::string section;
  for (const ReportFigure& f : figures) {
    if (f.section != section) {
      page->Heading(2, f.section);
      section = f.section;
    }
    page->Figure(RenderPng(f.plot), f.alt, f.caption);
  }
}

std::vector<ReportFigure> RunFigures(const RunData& run, const ReportOptions& options) {
  const std::vector<MethodTrack> tracks = MethodTracks(run);
  std::vector<ReportFigure> figures;
  TrajectoryFigures(run, tracks, options, &figures);
  CameraFigures(run, options, &figures);
  ErrorFigures(tracks, options, &figures);
  ImpactFigure(run, tracks, options, &figures);
  BoostFigures(run, options, &figures);
  return figures;
}

std::string RunReportHtml(const RunData& run, const ReportOptions& options) {
  HtmlPage page("irtrack run report: " + run.scenario_name);
  page.Paragraph("Run directory " + std::filesystem::absolute(run.dir).lexically_normal().string() +
                 ". Every figure and number below is read from its files.");
  for (const MethodData& m : run.methods) {
    if (!m.estimate.usable) {
      page.Paragraph("The " + MethodTitle(m.method) + " estimate (" + EstimateFile(m) +
                     ") is not usable: " + m.estimate.failure + ". Its plots are left out.");
    }
  }
  AppendFigures(RunFigures(run, options), &page);
  page.Heading(2, "Figures (the paper's Table III)");
  if (!run.summary_text.empty()) {
    const TextTable summary = ParseSummaryTable(run.summary_text, (run.dir / "run_summary.txt").string());
    if (!summary.header.empty()) {
      Table t;
      t.caption = summary.title + " (run_summary.txt)";
      t.header = summary.header;
      t.rows = summary.rows;
      page.AddTable(t);
    }
    page.AddTable(EstimateTable(run));
    page.Heading(3, "Run summary (run_summary.txt)");
    page.Preformatted(summary.rest);
  } else {
    page.Paragraph("run_summary.txt is absent; the figures come from the estimates.");
    page.AddTable(EstimateTable(run));
  }
  return page.Render();
}

}  // namespace irtrack::report
