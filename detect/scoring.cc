// SPDX-License-Identifier: MIT
#include "detect/scoring.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "core/config_reader.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "detect/centroid_detector.h"
#include "detect/cramer_rao.h"
#include "detect/dataset_io.h"
#include "detect/limb_mask.h"

namespace irtrack::detect {

namespace fs = std::filesystem;

namespace {

struct TruthRow {
  long long frame = 0;
  double t_s = 0.0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double signal_e = 0.0;
  double background_e = 0.0;
  double peak_snr = 0.0;
  bool visible = false;  // in_fov and visible
  std::string phase;
};

bool Flag(const CsvTable& t, size_t r, size_t c) {
  const std::string& s = t.Text(r, c);
  if (s == "1" || s == "true" || s == "True") return true;
  if (s == "0" || s == "false" || s == "False") return false;
  throw InputError(t.name() + ":" + std::to_string(r + 2) + ": column '" + t.header()[c] +
                   "': expected 0/1 or true/false, got '" + s + "'");
}

std::vector<TruthRow> ReadTruth(const fs::path& path) {
  const CsvTable t = CsvTable::Read(path);
  const size_t c_frame = t.Column("frame"), c_t = t.Column("t_s"),
               c_cu = t.Column("centroid_u_px"), c_cv = t.Column("centroid_v_px"),
               c_sig = t.Column("signal_e"), c_bg = t.Column("background_e"),
               c_snr = t.Column("peak_snr"), c_fov = t.Column("in_fov"),
               c_vis = t.Column("visible"), c_phase = t.Column("phase");
  std::vector<TruthRow> rows;
  for (size_t r = 0; r < t.rows(); ++r) {
    TruthRow row;
    row.frame = t.Integer(r, c_frame);
    row.t_s = t.Number(r, c_t);
    row.visible = Flag(t, r, c_fov) && Flag(t, r, c_vis);
    row.centroid = Eigen::Vector2d(t.Number(r, c_cu, true), t.Number(r, c_cv, true));
    row.signal_e = t.Number(r, c_sig, true);
    row.background_e = t.Number(r, c_bg, true);
    row.peak_snr = t.Number(r, c_snr, true);
    row.phase = t.Text(r, c_phase);
    if (row.visible && !row.centroid.allFinite()) row.visible = false;
    rows.push_back(row);
  }
  return rows;
}

// Accumulates centroid errors.
class StatsAccumulator {
 public:
  void Add(const Eigen::Vector2d& error, const Eigen::Matrix2d& covariance, double crlb_var) {
    ++n_;
    su_ += error.x();
    sv_ += error.y();
    suu_ += error.x() * error.x();
    svv_ += error.y() * error.y();
    if (crlb_var > 0.0) {
      crlb_ += crlb_var;
      ++n_crlb_;
    }
    const double det = covariance.determinant();
    if (det > 0.0) {
      nees_ += 0.5 * error.dot(covariance.inverse() * error);
      ++n_nees_;
    }
  }
  CentroidStats Result() const {
    CentroidStats s;
    s.count = n_;
    if (n_ == 0) return s;
    s.bias_u_px = su_ / n_;
    s.bias_v_px = sv_ / n_;
    s.rms_u_px = std::sqrt(suu_ / n_);
    s.rms_v_px = std::sqrt(svv_ / n_);
    s.rms_px = std::sqrt(0.5 * (suu_ + svv_) / n_);
    if (n_crlb_ > 0) {
      s.crlb_px = std::sqrt(crlb_ / n_crlb_);
      s.ratio = s.rms_px / s.crlb_px;
    }
    if (n_nees_ > 0) s.nees = nees_ / n_nees_;
    return s;
  }

 private:
  long long n_ = 0, n_crlb_ = 0, n_nees_ = 0;
  double su_ = 0, sv_ = 0, suu_ = 0, svv_ = 0, crlb_ = 0, nees_ = 0;
};

// The truth's burn-out in the frame clock of a camera: the emission time
// of truth/events.yaml plus the light time <camera>/track.csv gives at the
// frame nearest to it. NaN when either file or the event is missing.
double ExactBurnoutFrameTime(const fs::path& dataset_dir, const std::string& camera_id) {
  constexpr double kSpeedOfLightMps = 299792458.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::error_code ec;
  const fs::path events = dataset_dir / "truth" / "events.yaml";
  const fs::path track = dataset_dir / camera_id / "track.csv";
  if (!fs::is_regular_file(events, ec) || !fs::is_regular_file(track, ec)) return nan;
  double t_bo = nan;
  try {
    const YAML::Node burnout = YAML::LoadFile(events.string())["events"]["burnout"];
    if (!burnout || !burnout["t_s"]) return nan;
    t_bo = burnout["t_s"].as<double>();
  } catch (const YAML::Exception&) {
    return nan;
  }
  const CsvTable t = CsvTable::Read(track);
  const size_t c_t = t.Column("t_s"), c_range = t.Column("range_m");
  double best = std::numeric_limits<double>::infinity(), light_s = nan;
  for (size_t r = 0; r < t.rows(); ++r) {
    const double range = t.Number(r, c_range, true);
    if (!std::isfinite(range)) continue;
    const double d = std::fabs(t.Number(r, c_t) - range / kSpeedOfLightMps - t_bo);
    if (d < best) {
      best = d;
      light_s = range / kSpeedOfLightMps;
    }
  }
  return t_bo + light_s;
}

CameraScore ScoreCamera(const fs::path& dataset_dir, const CameraDescription& camera,
                        const ScoreOptions& options) {
  const fs::path dir = dataset_dir / camera.id;
  const std::vector<TruthRow> all_truth = ReadTruth(dir / "truth.csv");
  std::error_code ec;
  if (!fs::is_regular_file(dir / "detections.csv", ec)) {
    throw InputError((dir / "detections.csv").string() +
                     ": no such file (run `irtrack detect` on the dataset first)");
  }
  const std::vector<Detection> detections = ReadDetectionsCsv(dir / "detections.csv", camera.id);
  std::vector<Track> tracks;
  if (fs::is_regular_file(dir / "tracks.csv", ec)) tracks = ReadTracksCsv(dir / "tracks.csv", camera.id);

  // Frames the dataset lacks (missing files) are not the detector's misses:
  // only truth rows with a frame file are scored (all rows when the frames
  // directory is absent, e.g. frames deleted after detection).
  std::vector<TruthRow> truth;
  if (fs::is_directory(dir / "frames", ec)) {
    std::set<long long> present;
    for (const FrameFile& f : ListFrames(dir / "frames", FrameFormat::kAuto)) present.insert(f.index);
    for (const TruthRow& row : all_truth) {
      if (present.count(row.frame)) truth.push_back(row);
    }
  } else {
    truth = all_truth;
  }
  CameraScore score;
  score.camera_id = camera.id;
  score.frames = static_cast<long long>(truth.size());
  score.frames_missing = static_cast<long long>(all_truth.size() - truth.size());
  std::map<long long, std::vector<size_t>> by_frame;
  for (size_t i = 0; i < detections.size(); ++i) by_frame[detections[i].frame_index].push_back(i);
  std::map<long long, const TruthRow*> truth_by_frame;
  for (const TruthRow& row : truth) truth_by_frame[row.frame] = &row;

  // Burn-out: the truth's cut-off in the frame clock when the dataset has
  // truth/events.yaml and track.csv, else the first frame whose phase is
  // not boost, after a boost frame.
  for (size_t i = 1; i < all_truth.size(); ++i) {
    if (all_truth[i - 1].phase == "boost" && all_truth[i].phase != "boost") {
      score.burnout_truth_known = true;
      score.burnout_truth_s = all_truth[i].t_s;
      break;
    }
  }
  const double exact_burnout_s = ExactBurnoutFrameTime(dataset_dir, camera.id);
  if (std::isfinite(exact_burnout_s)) {
    score.burnout_truth_known = true;
    score.burnout_truth_exact = true;
    score.burnout_truth_s = exact_burnout_s;
  }
  auto in_tail = [&](double t_s) {
    return score.burnout_truth_known && t_s > score.burnout_truth_s &&
           t_s <= score.burnout_truth_s + options.tail_window_s;
  };
  StatsAccumulator plume_boost, plume_tail;
  double nu2 = 0.0, nv2 = 0.0;
  long long n_normalized = 0;

  const size_t bins = options.snr_bin_edges.size();
  std::vector<StatsAccumulator> bin_stats(bins);
  score.snr_bins.resize(bins);
  for (size_t b = 0; b < bins; ++b) {
    score.snr_bins[b].snr_min = options.snr_bin_edges[b];
    score.snr_bins[b].snr_max =
        b + 1 < bins ? options.snr_bin_edges[b + 1] : std::numeric_limits<double>::infinity();
  }
  std::map<std::string, StatsAccumulator> phase_stats;
  std::map<std::string, PhaseScore> phases;
  StatsAccumulator all, point;
  std::vector<char> matched(detections.size(), 0);
  score.limb_band_known = camera.has_pose;
  const cv::Mat1b band = LimbExclusionMask(camera, options.limb_exclusion_px);
  auto in_band = [&](const Eigen::Vector2d& p) {
    if (band.empty()) return false;
    const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
    return x >= 0 && y >= 0 && x < band.cols && y < band.rows && band(y, x) != 0;
  };
  // Frames the detector processed: those in the truth (every rendered frame).
  for (const TruthRow& row : truth) {
    if (!row.visible) continue;
    ++score.visible;
    const bool banded = in_band(row.centroid);
    score.visible_in_limb_band += banded;
    PhaseScore& phase = phases[row.phase];
    phase.phase = row.phase;
    ++phase.visible;
    size_t bin = 0;
    while (bin + 1 < bins && row.peak_snr >= options.snr_bin_edges[bin + 1]) ++bin;
    ++score.snr_bins[bin].visible;
    const auto it = by_frame.find(row.frame);
    if (it == by_frame.end()) continue;
    size_t best = detections.size();
    double best_d = options.match_gate_px;
    for (size_t i : it->second) {
      const double d = (detections[i].pixel - row.centroid).norm();
      if (d <= best_d) {
        best_d = d;
        best = i;
      }
    }
    if (best == detections.size()) continue;
    matched[best] = 1;
    ++score.detected;
    score.detected_in_limb_band += banded;
    ++phase.detected;
    ++score.snr_bins[bin].detected;
    const Detection& d = detections[best];
    double crlb_var = 0.0;
    if (camera.psf_sigma_px > 0.0 && row.signal_e > 0.0 && std::isfinite(row.background_e)) {
      PointSourceModel model;
      model.psf_sigma_px = camera.psf_sigma_px;
      model.flux_e = row.signal_e;
      model.background_e_per_px = std::max(0.0, row.background_e);
      model.read_noise_e = camera.read_noise_e;
      model.extra_variance_e2 = camera.gain_e_per_dn * camera.gain_e_per_dn / 12.0;
      const CentroidBound bound = PointSourceCramerRao(row.centroid.x(), row.centroid.y(), model);
      crlb_var = 0.5 * (bound.sigma_u_px * bound.sigma_u_px + bound.sigma_v_px * bound.sigma_v_px);
    }
    const Eigen::Vector2d error = d.pixel - row.centroid;
    all.Add(error, d.pixel_covariance, crlb_var);
    if (!(d.flags & (kFlagExtended | kFlagSaturated | kFlagFitFailed))) {
      point.Add(error, d.pixel_covariance, crlb_var);
    }
    phase_stats[row.phase].Add(error, d.pixel_covariance, crlb_var);
    if (row.phase == "boost") {
      plume_boost.Add(error, d.pixel_covariance, 0.0);
      score.plume.plume_fit += (d.flags & kFlagPlumeFit) != 0;
      score.plume.saturated += (d.flags & kFlagSaturated) != 0;
      if (d.pixel_covariance(0, 0) > 0.0 && d.pixel_covariance(1, 1) > 0.0) {
        nu2 += error.x() * error.x() / d.pixel_covariance(0, 0);
        nv2 += error.y() * error.y() / d.pixel_covariance(1, 1);
        ++n_normalized;
      }
    } else if (in_tail(row.t_s)) {
      plume_tail.Add(error, d.pixel_covariance, 0.0);
    }
    bin_stats[bin].Add(error, d.pixel_covariance, crlb_var);
  }
  score.false_alarms = static_cast<long long>(std::count(matched.begin(), matched.end(), 0));
  const long long frames = std::max<long long>(1, score.frames);
  score.false_alarms_per_frame = double(score.false_alarms) / frames;
  score.false_alarms_per_pixel =
      score.false_alarms_per_frame / (double(camera.width_px) * camera.height_px);
  score.pd = score.visible > 0 ? double(score.detected) / score.visible : 0.0;
  const long long outside = score.visible - score.visible_in_limb_band;
  score.pd_outside_limb_band =
      outside > 0 ? double(score.detected - score.detected_in_limb_band) / outside : 0.0;
  score.centroid = all.Result();
  score.plume.boost = plume_boost.Result();
  score.plume.tail = plume_tail.Result();
  if (n_normalized > 0) {
    score.plume.normalized_rms_u = std::sqrt(nu2 / n_normalized);
    score.plume.normalized_rms_v = std::sqrt(nv2 / n_normalized);
  }
  score.point_centroid = point.Result();
  for (auto& [name, phase] : phases) {
    phase.pd = phase.visible > 0 ? double(phase.detected) / phase.visible : 0.0;
    phase.centroid = phase_stats[name].Result();
    score.phases.push_back(phase);
  }
  for (size_t b = 0; b < bins; ++b) {
    SnrBinScore& s = score.snr_bins[b];
    s.pd = s.visible > 0 ? double(s.detected) / s.visible : 0.0;
    s.centroid = bin_stats[b].Result();
  }

  // Tracks: true when most of their detections match the truth.
  std::vector<char> covered(truth.size(), 0);
  std::map<long long, size_t> truth_index;
  for (size_t i = 0; i < truth.size(); ++i) truth_index[truth[i].frame] = i;
  score.tracks = static_cast<long long>(tracks.size());
  for (const Track& track : tracks) {
    long long good = 0;
    for (const Detection& d : track.detections) {
      const auto it = truth_by_frame.find(d.frame_index);
      if (it != truth_by_frame.end() && it->second->visible &&
          (d.pixel - it->second->centroid).norm() <= options.match_gate_px) {
        ++good;
      }
    }
    if (2 * good > static_cast<long long>(track.detections.size())) {
      ++score.true_tracks;
      for (const Detection& d : track.detections) {
        const auto it = truth_index.find(d.frame_index);
        if (it != truth_index.end()) covered[it->second] = 1;
        if (in_tail(d.t_s)) {
          score.plume.tail_tracked_s = std::max(score.plume.tail_tracked_s, d.t_s - score.burnout_truth_s);
        }
      }
    } else {
      ++score.false_tracks;
    }
  }
  long long covered_visible = 0;
  for (size_t i = 0; i < truth.size(); ++i) covered_visible += (covered[i] && truth[i].visible);
  score.track_coverage = score.visible > 0 ? double(covered_visible) / score.visible : 0.0;

  if (fs::is_regular_file(dir / "burnout.yaml", ec)) {
    score.burnout = ReadBurnoutYaml(dir / "burnout.yaml");
  }
  if (score.burnout_truth_known && score.burnout.found) {
    score.burnout_error_s = score.burnout.t_s - score.burnout_truth_s;
    score.burnout_error_frames = score.burnout_error_s * camera.frame_rate_hz;
  }
  return score;
}

void EmitStats(YAML::Emitter& out, const CentroidStats& s) {
  out << YAML::BeginMap;
  out << YAML::Key << "count" << YAML::Value << s.count;
  out << YAML::Key << "bias_u_px" << YAML::Value << s.bias_u_px;
  out << YAML::Key << "bias_v_px" << YAML::Value << s.bias_v_px;
  out << YAML::Key << "rms_u_px" << YAML::Value << s.rms_u_px;
  out << YAML::Key << "rms_v_px" << YAML::Value << s.rms_v_px;
  out << YAML::Key << "rms_px" << YAML::Value << s.rms_px;
  out << YAML::Key << "crlb_px" << YAML::Value << s.crlb_px;
  out << YAML::Key << "rms_over_crlb" << YAML::Value << s.ratio;
  out << YAML::Key << "normalized_error" << YAML::Value << s.nees;
  out << YAML::EndMap;
}

}  // namespace

void ScoreOptions::Validate() const {
  if (limb_exclusion_px < 0 || limb_exclusion_px > DetectOptions::kMaxLimbExclusionPx) {
    throw ConfigError("--limb-exclusion-px = " + std::to_string(limb_exclusion_px) + " must be in [0, " +
                      std::to_string(DetectOptions::kMaxLimbExclusionPx) + "] (as irtrack detect's)");
  }
  if (!(std::isfinite(match_gate_px) && match_gate_px > 0.0)) {
    throw ConfigError("--gate-px = " + FormatNumber(match_gate_px) + " must be positive");
  }
  if (snr_bin_edges.empty() || !std::is_sorted(snr_bin_edges.begin(), snr_bin_edges.end())) {
    throw ConfigError("score options: snr_bin_edges must be a non-empty increasing list");
  }
}

std::vector<CameraScore> ScoreDataset(const fs::path& dataset_dir, const ScoreOptions& options) {
  options.Validate();
  const std::vector<CameraDescription> cameras = LoadCameras(dataset_dir / "cameras.yaml");
  std::vector<CameraScore> scores;
  std::error_code ec;
  for (const CameraDescription& camera : cameras) {
    if (!fs::is_regular_file(dataset_dir / camera.id / "truth.csv", ec)) continue;
    scores.push_back(ScoreCamera(dataset_dir, camera, options));
  }
  if (scores.empty()) {
    throw InputError(dataset_dir.string() + ": no camera has a truth.csv to score against");
  }
  return scores;
}

std::string ScoreReportYaml(const std::vector<CameraScore>& scores, const ScoreOptions& options) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "schema_version" << YAML::Value << 1;
  out << YAML::Key << "match_gate_px" << YAML::Value << options.match_gate_px;
  out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const CameraScore& s : scores) {
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << s.camera_id;
    out << YAML::Key << "frames" << YAML::Value << s.frames;
    out << YAML::Key << "frames_missing" << YAML::Value << s.frames_missing;
    out << YAML::Key << "visible_frames" << YAML::Value << s.visible;
    out << YAML::Key << "detected" << YAML::Value << s.detected;
    out << YAML::Key << "detection_probability" << YAML::Value << s.pd;
    out << YAML::Key << "detection_probability_outside_limb_band" << YAML::Value
        << s.pd_outside_limb_band;
    out << YAML::Key << "limb_band" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "known" << YAML::Value << s.limb_band_known;
    out << YAML::Key << "exclusion_px" << YAML::Value << options.limb_exclusion_px;
    out << YAML::Key << "visible_frames" << YAML::Value << s.visible_in_limb_band;
    out << YAML::Key << "detected" << YAML::Value << s.detected_in_limb_band;
    out << YAML::EndMap;
    out << YAML::Key << "false_alarms" << YAML::Value << s.false_alarms;
    out << YAML::Key << "false_alarms_per_frame" << YAML::Value << s.false_alarms_per_frame;
    out << YAML::Key << "false_alarms_per_pixel" << YAML::Value << s.false_alarms_per_pixel;
    out << YAML::Key << "centroid" << YAML::Value;
    EmitStats(out, s.centroid);
    out << YAML::Key << "centroid_point_sources" << YAML::Value;
    EmitStats(out, s.point_centroid);
    out << YAML::Key << "phases" << YAML::Value << YAML::BeginSeq;
    for (const PhaseScore& p : s.phases) {
      out << YAML::BeginMap;
      out << YAML::Key << "phase" << YAML::Value << p.phase;
      out << YAML::Key << "visible_frames" << YAML::Value << p.visible;
      out << YAML::Key << "detection_probability" << YAML::Value << p.pd;
      out << YAML::Key << "centroid" << YAML::Value;
      EmitStats(out, p.centroid);
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
    out << YAML::Key << "snr_bins" << YAML::Value << YAML::BeginSeq;
    for (const SnrBinScore& b : s.snr_bins) {
      out << YAML::BeginMap;
      out << YAML::Key << "peak_snr_min" << YAML::Value << b.snr_min;
      out << YAML::Key << "peak_snr_max" << YAML::Value;
      if (std::isfinite(b.snr_max)) {
        out << b.snr_max;
      } else {
        out << ".inf";
      }
      out << YAML::Key << "visible_frames" << YAML::Value << b.visible;
      out << YAML::Key << "detection_probability" << YAML::Value << b.pd;
      out << YAML::Key << "centroid" << YAML::Value;
      EmitStats(out, b.centroid);
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
    out << YAML::Key << "tracks" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "confirmed" << YAML::Value << s.tracks;
    out << YAML::Key << "true" << YAML::Value << s.true_tracks;
    out << YAML::Key << "false" << YAML::Value << s.false_tracks;
    out << YAML::Key << "coverage_of_visible_frames" << YAML::Value << s.track_coverage;
    out << YAML::EndMap;
    out << YAML::Key << "plume" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "boost_centroid" << YAML::Value;
    EmitStats(out, s.plume.boost);
    out << YAML::Key << "boost_normalized_rms_u" << YAML::Value << s.plume.normalized_rms_u;
    out << YAML::Key << "boost_normalized_rms_v" << YAML::Value << s.plume.normalized_rms_v;
    out << YAML::Key << "boost_plume_fit" << YAML::Value << s.plume.plume_fit;
    out << YAML::Key << "boost_saturated" << YAML::Value << s.plume.saturated;
    out << YAML::Key << "tail_window_s" << YAML::Value << options.tail_window_s;
    out << YAML::Key << "tail_centroid" << YAML::Value;
    EmitStats(out, s.plume.tail);
    out << YAML::Key << "tail_tracked_s" << YAML::Value << s.plume.tail_tracked_s;
    if (s.burnout_truth_known && s.burnout.found) {
      out << YAML::Key << "burnout_error_s" << YAML::Value << s.burnout_error_s;
      out << YAML::Key << "burnout_sigma_s" << YAML::Value << s.burnout.sigma_s;
    }
    out << YAML::EndMap;
    out << YAML::Key << "burnout" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "truth_known" << YAML::Value << s.burnout_truth_known;
    out << YAML::Key << "truth_exact" << YAML::Value << s.burnout_truth_exact;
    if (s.burnout_truth_known) out << YAML::Key << "truth_t_s" << YAML::Value << s.burnout_truth_s;
    out << YAML::Key << "found" << YAML::Value << s.burnout.found;
    out << YAML::Key << "method" << YAML::Value << s.burnout.method;
    if (s.burnout.found) {
      out << YAML::Key << "estimate_t_s" << YAML::Value << s.burnout.t_s;
      out << YAML::Key << "sigma_s" << YAML::Value << s.burnout.sigma_s;
    }
    if (s.burnout_truth_known && s.burnout.found) {
      out << YAML::Key << "error_s" << YAML::Value << s.burnout_error_s;
      out << YAML::Key << "error_frames" << YAML::Value << s.burnout_error_frames;
    }
    out << YAML::EndMap;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string ScoreTable(const std::vector<CameraScore>& scores) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof(line), "%-10s %7s %6s %9s %9s %9s %9s %8s %8s %6s %6s %10s\n",
                "camera", "Pd", "limb", "FA/frame", "FA/pixel", "bias_u", "bias_v", "rms_px",
                "crlb_px", "ratio", "tracks", "burnout_s");
  out << line;
  for (const CameraScore& s : scores) {
    const CentroidStats& c = s.point_centroid.count > 0 ? s.point_centroid : s.centroid;
    char burn[32] = "-";
    if (s.burnout_truth_known && s.burnout.found) {
      std::snprintf(burn, sizeof(burn), "%+.3f", s.burnout_error_s);
    }
    std::snprintf(line, sizeof(line),
                  "%-10s %7.4f %6lld %9.3g %9.3g %+9.4f %+9.4f %8.4f %8.4f %6.3f %3lld/%-2lld %10s\n",
                  s.camera_id.c_str(), s.pd, s.visible_in_limb_band, s.false_alarms_per_frame,
                  s.false_alarms_per_pixel,
                  c.bias_u_px, c.bias_v_px, c.rms_px, c.crlb_px, c.ratio, s.true_tracks, s.tracks,
                  burn);
    out << line;
  }
  out << "(Pd over all visible frames; limb: visible frames in the Earth's limb band the "
         "detector excludes; centroid columns: point-source detections; tracks: "
         "true/confirmed; burnout: estimate - truth)\n";
  for (const CameraScore& s : scores) {
    if (s.plume.boost.count == 0 && !s.burnout.found) continue;
    char note[256];
    std::snprintf(note, sizeof(note),
                  "%s plume: boost %lld frames (%lld model-fitted), rms u %.4f v %.4f px, "
                  "normalized rms u %.2f v %.2f; tail tracked %.1f s",
                  s.camera_id.c_str(), s.plume.boost.count, s.plume.plume_fit, s.plume.boost.rms_u_px,
                  s.plume.boost.rms_v_px, s.plume.normalized_rms_u, s.plume.normalized_rms_v,
                  s.plume.tail_tracked_s);
    out << note;
    if (s.burnout_truth_known && s.burnout.found) {
      std::snprintf(note, sizeof(note), "; burn-out %+.4f s (sigma %.4f, %s)", s.burnout_error_s,
                    s.burnout.sigma_s, s.burnout.method.c_str());
      out << note;
    }
    out << "\n";
  }
  for (const CameraScore& s : scores) {
    if (s.visible_in_limb_band == 0) continue;
    char note[160];
    std::snprintf(note, sizeof(note), "%s: Pd outside the limb band %.4f (%lld of %lld visible frames in it)\n",
                  s.camera_id.c_str(), s.pd_outside_limb_band, s.visible_in_limb_band, s.visible);
    out << note;
  }
  return out.str();
}

std::string ScoreAndWriteReport(const fs::path& dataset_dir, const ScoreOptions& options) {
  const std::vector<CameraScore> scores = ScoreDataset(dataset_dir, options);
  WriteFileAtomically(dataset_dir / "detection_report.yaml", ScoreReportYaml(scores, options));
  return ScoreTable(scores);
}

}  // namespace irtrack::detect
