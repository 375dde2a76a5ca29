// SPDX-License-Identifier: MIT
#include "estimate/trajectory_export.h"

#include <ceres/jet.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "core/csv.h"
#include "core/error.h"
#include "core/markup.h"
#include "core/units.h"
#include "estimate/impact.h"

namespace irtrack::estimate {

namespace {

using Jet = ceres::Jet<double, 7>;

std::string Format(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char escaped[8];
      std::snprintf(escaped, sizeof(escaped), "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += escaped;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// The OEM's CREATION_DATE: now, or SOURCE_DATE_EPOCH (seconds since 1970).
UtcTime CreationTime() {
  UtcTime t;
  if (const char* fixed = std::getenv("SOURCE_DATE_EPOCH"); fixed != nullptr && *fixed != '\0') {
    char* end = nullptr;
    const long long seconds = std::strtoll(fixed, &end, 10);
    if (end != fixed && *end == '\0' && seconds >= 0) {
      t.seconds = seconds;
      return t;
    }
  }
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  t.seconds = std::chrono::duration_cast<std::chrono::seconds>(now).count();
  return t;
}

// The OEM's time format: ISO without the zone letter (TIME_SYSTEM says UTC).
std::string OemTime(const UtcTime& t) {
  std::string s = t.Iso(6);
  s.pop_back();
  return s;
}

}  // namespace

std::vector<TrajectorySample> SampleTrajectory(const sim::BallisticModel& model, double epoch_s,
                                               const sim::Vector6<double>& state, double log_drag_factor,
                                               const Eigen::Matrix<double, 7, 7>& covariance, double end_s,
                                               double step_s) {
  IRTRACK_CHECK(step_s > 0.0 && std::isfinite(end_s) && end_s >= epoch_s) << "step " << step_s << " end " << end_s;
  std::vector<double> times;
  for (long long k = 0;; ++k) {
    const double t = epoch_s + static_cast<double>(k) * step_s;
    if (t >= end_s - 1e-9) break;
    times.push_back(t);
  }
  times.push_back(end_s);
  sim::Vector6<Jet> x0;
  for (int i = 0; i < 6; ++i) x0[i] = Jet(state[i], i);
  const Jet drag = exp(Jet(log_drag_factor, 6));
  const std::vector<sim::Vector6<Jet>> at = sim::PropagateToTimes(model, epoch_s, x0, times, drag);
  std::vector<TrajectorySample> out(times.size());
  for (size_t k = 0; k < times.size(); ++k) {
    Eigen::Matrix<double, 6, 7> j;
    for (int i = 0; i < 6; ++i) {
      out[k].state[i] = at[k][i].a;
      j.row(i) = at[k][i].v.transpose();
    }
    out[k].t_s = times[k];
    out[k].covariance = j * covariance * j.transpose();
    out[k].covariance = 0.5 * (out[k].covariance + out[k].covariance.transpose()).eval();
  }
  return out;
}

std::vector<TrajectorySample> SampleEstimatedTrajectory(const EstimationResult& result, double step_s) {
  if (!result.IsUsable()) return {};
  const TrajectoryEstimate& e = result.estimate;
  return SampleTrajectory(result.model.dynamics, e.epoch_s, e.state, e.log_drag_factor, e.full_covariance,
                          result.impact.t_s, step_s);
}

std::string TrajectoryCsv(const std::vector<TrajectorySample>& samples, const UtcTime& epoch) {
  CsvWriter csv({"t_s", "utc", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "lat_deg", "lon_deg",
                 "alt_m", "sigma_x_m", "sigma_y_m", "sigma_z_m", "sigma_east_m", "sigma_north_m", "sigma_up_m"});
  for (const TrajectorySample& s : samples) {
    const sim::Geodetic g = sim::GeodeticFromEcef(s.state.head<3>());
    const Eigen::Matrix3d enu = sim::EnuFromEcef(g.latitude_rad, g.longitude_rad);
    const Eigen::Matrix3d p = s.covariance.topLeftCorner<3, 3>();
    const Eigen::Matrix3d p_enu = enu * p * enu.transpose();
    csv.Add(s.t_s, 12).Add(epoch.Plus(s.t_s).Iso(6));
    for (int i = 0; i < 6; ++i) csv.Add(s.state[i], 15);
    csv.Add(RadToDeg(g.latitude_rad), 12).Add(RadToDeg(g.longitude_rad), 12).Add(g.height_m, 12);
    for (int i = 0; i < 3; ++i) csv.Add(std::sqrt(std::max(p(i, i), 0.0)), 8);
    for (int i = 0; i < 3; ++i) csv.Add(std::sqrt(std::max(p_enu(i, i), 0.0)), 8);
    csv.EndRow();
  }
  return csv.text();
}

std::string OemText(const std::vector<TrajectorySample>& samples, const UtcTime& epoch, const OemHeader& header) {
  IRTRACK_CHECK(!samples.empty()) << "an OEM needs at least one state";
  std::ostringstream out;
  out << "CCSDS_OEM_VERS = 2.0\n";
  if (!header.comment.empty()) out << "COMMENT " << header.comment << "\n";
  out << "CREATION_DATE = " << OemTime(CreationTime()) << "\n";
  out << "ORIGINATOR = irtrack\n\n";
  out << "META_START\n";
  out << "OBJECT_NAME = " << header.object_name << "\n";
  out << "OBJECT_ID = " << header.object_id << "\n";
  out << "CENTER_NAME = EARTH\n";
  out << "REF_FRAME = ITRF\n";
  out << "TIME_SYSTEM = UTC\n";
  out << "START_TIME = " << OemTime(epoch.Plus(samples.front().t_s)) << "\n";
  out << "STOP_TIME = " << OemTime(epoch.Plus(samples.back().t_s)) << "\n";
  out << "META_STOP\n\n";
  out << "COMMENT state: x y z [km] vx vy vz [km/s], WGS84 Earth-fixed (ITRF to ~1 m)\n";
  for (const TrajectorySample& s : samples) {
    out << OemTime(epoch.Plus(s.t_s));
    for (int i = 0; i < 6; ++i) out << " " << Format("%.9f", s.state[i] / 1e3);
    out << "\n";
  }
  out << "\nCOVARIANCE_START\n";
  for (const TrajectorySample& s : samples) {
    out << "EPOCH = " << OemTime(epoch.Plus(s.t_s)) << "\n";
    out << "COV_REF_FRAME = ITRF\n";
    // Lower triangle, row by row, in km^2, km^2/s, km^2/s^2.
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c <= r; ++c) out << (c ? " " : "") << Format("%.12e", s.covariance(r, c) / 1e6);
      out << "\n";
    }
  }
  out << "COVARIANCE_STOP\n";
  return out.str();
}

std::vector<Eigen::Vector2d> EllipseRing(const GroundRegion& region, double probability, int vertices) {
  IRTRACK_CHECK(probability > 0.0 && probability < 1.0 && vertices >= 8) << probability << " " << vertices;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(0.5 *
                                                          (region.covariance_en + region.covariance_en.transpose()));
  Eigen::Matrix2d axes = eig.eigenvectors();
  if (axes.determinant() < 0.0) axes.col(1) = -axes.col(1);  // right-handed: the ring turns counter-clockwise
  const Eigen::Vector2d sigma = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const double k = std::sqrt(-2.0 * std::log(1.0 - probability));  // chi-square 2 dof quantile, square root
  const Eigen::Vector3d origin = sim::EcefFromGeodetic(region.centre);
  const Eigen::Matrix3d ecef_from_enu =
      sim::EnuFromEcef(region.centre.latitude_rad, region.centre.longitude_rad).transpose();
  std::vector<Eigen::Vector2d> ring;
  for (int i = 0; i <= vertices; ++i) {
    const double theta = 2.0 * kPi * (i % vertices) / vertices;
    const Eigen::Vector2d en = axes * (k * sigma.cwiseProduct(Eigen::Vector2d(std::cos(theta), std::sin(theta))));
    const sim::Geodetic g = sim::GeodeticFromEcef(origin + ecef_from_enu * Eigen::Vector3d(en.x(), en.y(), 0.0));
    ring.emplace_back(RadToDeg(g.longitude_rad), RadToDeg(g.latitude_rad));
  }
  return ring;
}

GroundRegion ImpactRegion(const ImpactPrediction& impact) {
  GroundRegion r;
  r.name = "impact";
  r.centre = impact.geodetic;
  r.covariance_en = impact.covariance_en;
  r.t_s = impact.t_s;
  r.sigma_t_s = impact.sigma_t_s;
  return r;
}

namespace {

constexpr double kRingProbabilities[] = {0.5, 0.9};

}  // namespace

std::string RegionsGeoJson(const std::vector<GroundRegion>& regions, const UtcTime& epoch, const std::string& title) {
  std::ostringstream out;
  out << "{\"type\": \"FeatureCollection\", \"name\": " << JsonString(title) << ", \"features\": [";
  bool first = true;
  for (const GroundRegion& r : regions) {
    const GroundEllipse e = EllipseFromCovariance(r.covariance_en);
    const std::string common = "\"event\": " + JsonString(r.name) + ", \"t_s\": " + Format("%.6f", r.t_s) +
                               ", \"utc\": " + JsonString(epoch.Plus(r.t_s).Iso(3)) +
                               ", \"sigma_t_s\": " + Format("%.6g", r.sigma_t_s);
    out << (first ? "" : ",") << "\n  {\"type\": \"Feature\", \"properties\": {" << common
        << ", \"semi_major_1sigma_m\": " << Format("%.6g", e.a_m) << ", \"semi_minor_1sigma_m\": "
        << Format("%.6g", e.b_m) << ", \"major_axis_azimuth_deg\": " << Format("%.6g", RadToDeg(e.azimuth_rad))
        << ", \"cep50_m\": " << Format("%.6g", e.cep50_m) << ", \"cep90_m\": " << Format("%.6g", e.cep90_m)
        << "}, \"geometry\": {\"type\": \"Point\", \"coordinates\": ["
        << Format("%.10f", RadToDeg(r.centre.longitude_rad)) << ", " << Format("%.10f", RadToDeg(r.centre.latitude_rad))
        << "]}}";
    first = false;
    for (const double p : kRingProbabilities) {
      out << ",\n  {\"type\": \"Feature\", \"properties\": {" << common << ", \"confidence\": " << Format("%.2f", p)
          << "}, \"geometry\": {\"type\": \"Polygon\", \"coordinates\": [[";
      const std::vector<Eigen::Vector2d> ring = EllipseRing(r, p);
      for (size_t i = 0; i < ring.size(); ++i) {
        out << (i ? ", " : "") << "[" << Format("%.10f", ring[i].x()) << ", " << Format("%.10f", ring[i].y()) << "]";
      }
      out << "]]}}";
    }
  }
  out << "\n]}\n";
  return out.str();
}

std::string RegionsKml(const std::vector<GroundRegion>& regions, const UtcTime& epoch, const std::string& title) {
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n"
      << "<name>" << EscapeXml(title) << "</name>\n";
  for (const GroundRegion& r : regions) {
    const GroundEllipse e = EllipseFromCovariance(r.covariance_en);
    out << "<Placemark><name>" << EscapeXml(r.name) << "</name><description>" << EscapeXml(epoch.Plus(r.t_s).Iso(3))
        << " +/- " << Format("%.3g", r.sigma_t_s) << " s; 1-sigma semi-axes " << Format("%.4g", e.a_m) << " x "
        << Format("%.4g", e.b_m) << " m, major axis at " << Format("%.4g", RadToDeg(e.azimuth_rad))
        << " deg from north; CEP50 " << Format("%.4g", e.cep50_m) << " m</description><Point><coordinates>"
        << Format("%.10f", RadToDeg(r.centre.longitude_rad)) << "," << Format("%.10f", RadToDeg(r.centre.latitude_rad))
        << ",0</coordinates></Point></Placemark>\n";
    for (const double p : kRingProbabilities) {
      out << "<Placemark><name>" << EscapeXml(r.name) << " " << static_cast<int>(std::lround(100 * p))
          << " %</name><Polygon><outerBoundaryIs><LinearRing><coordinates>";
      for (const Eigen::Vector2d& v : EllipseRing(r, p)) {
        out << Format("%.10f", v.x()) << "," << Format("%.10f", v.y()) << ",0 ";
      }
      out << "</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>\n";
    }
  }
  out << "</Document>\n</kml>\n";
  return out.str();
}

}  // namespace irtrack::estimate
