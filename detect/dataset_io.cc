// SPDX-License-Identifier: MIT
#include "detect/dataset_io.h"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "core/config_reader.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/threads.h"
#include "core/output_dir.h"
#include "detect/limb_mask.h"

namespace irtrack::detect {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxImageSidePx = 65536;
constexpr double kMaxFrameRateHz = 1e5;
constexpr double kMaxTimeS = 1e9;
// Progress bar refresh interval [s] and width [characters].
constexpr double kProgressIntervalS = 0.1;
constexpr int kProgressBarWidth = 40;
// Digits written for positions [px] and times [s]: 1e-9 px is far below any
// centroid noise, and 12 significant digits keep times to microseconds over
// a 1e6 s scenario.
constexpr int kCsvDigits = 12;

const std::vector<std::string> kDetectionColumns = {
    "frame", "t_s", "u_px", "v_px", "sigma_u_px", "sigma_v_px", "cov_uv_px2", "flux_e", "snr",
    "flags", "plume_axis_u_px", "plume_axis_v_px"};
const std::vector<std::string> kTrackColumns = {"track_id", "frame", "t_s", "u_px", "v_px",
                                                "sigma_u_px", "sigma_v_px", "cov_uv_px2",
                                                "flux_e", "snr", "plume_axis_u_px", "plume_axis_v_px"};
// Columns added after files were written without them: read when present.
const std::vector<std::string> kOptionalColumns = {"plume_axis_u_px", "plume_axis_v_px"};

double SaturationDn(double bias_dn, double full_well_e, double gain_e_per_dn, int adc_bits) {
  const double adc_max = std::ldexp(1.0, adc_bits) - 1.0;
  if (full_well_e > 0.0 && gain_e_per_dn > 0.0) {
    return std::min(adc_max, std::floor(bias_dn + full_well_e / gain_e_per_dn));
  }
  return adc_max;
}

void CheckCameraId(const ConfigReader& reader, const std::string& id) {
  if (id.find('/') != std::string::npos || id == "." || id == "..") {
    reader.Fail("id", "= '" + id + "' must be a plain name (it names a directory)");
  }
}

// Progress on stderr when it is a terminal.
class Progress {
 public:
  Progress(std::string label, long long total, bool enabled)
      : label_(std::move(label)), total_(total), enabled_(enabled && ::isatty(STDERR_FILENO)) {}
  ~Progress() {
    if (enabled_ && printed_) std::fprintf(stderr, "\n");
  }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void Update(long long done) {
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    if (printed_ && done < total_ &&
        std::chrono::duration<double>(now - last_).count() < kProgressIntervalS) {
      return;
    }
    last_ = now;
    printed_ = true;
    const int filled = total_ > 0 ? static_cast<int>(kProgressBarWidth * done / total_) : 0;
    std::fprintf(stderr, "\r%s [%s%s] %lld/%lld frames", label_.c_str(),
                 std::string(filled, '#').c_str(),
                 std::string(kProgressBarWidth - filled, '.').c_str(), done, total_);
    std::fflush(stderr);
  }

 private:
  std::string label_;
  long long total_;
  bool enabled_;
  bool printed_ = false;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point last_;
};

std::string Ranges(const std::vector<long long>& values) {
  std::ostringstream out;
  for (size_t i = 0; i < values.size();) {
    size_t j = i;
    while (j + 1 < values.size() && values[j + 1] == values[j] + 1) ++j;
    if (i > 0) out << ", ";
    out << values[i];
    if (j > i) out << "-" << values[j];
    i = j + 1;
  }
  return out.str();
}

void WriteCameraOutputs(const fs::path& out_dir, const std::string& camera_id,
                        const std::vector<FrameDetections>& frames, const std::vector<Track>& tracks,
                        const BurnoutEstimate& burnout) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw InputError(out_dir.string() + ": cannot create directory: " + ec.message());
  WriteFileAtomically(out_dir / "detections.csv", DetectionsCsv(frames));
  WriteFileAtomically(out_dir / "tracks.csv", TracksCsv(tracks));
  WriteFileAtomically(out_dir / "burnout.yaml", BurnoutYaml(camera_id, burnout));
}

// What a camera's run writes, kept until every camera has succeeded.
struct CameraOutputs {
  fs::path dir;
  std::string camera_id;
  std::vector<FrameDetections> frames;
  std::vector<Track> tracks;
  BurnoutEstimate burnout;
  void Write() const { WriteCameraOutputs(dir, camera_id, frames, tracks, burnout); }
};

CameraDetectSummary RunCamera(const std::vector<FrameFile>& files, const CameraDescription& camera,
                              const fs::path& out_dir, const DetectRunOptions& options, CameraOutputs* outputs) {
  CameraDetectSummary summary;
  summary.camera_id = camera.id;
  summary.missing_frames = MissingFrames(files);
  if (!summary.missing_frames.empty()) {
    std::cerr << "irtrack: warning: camera " << camera.id << ": "
              << summary.missing_frames.size() << " missing frame(s) ("
              << Ranges(summary.missing_frames) << "): treated as gaps\n";
  }
  const auto start = std::chrono::steady_clock::now();
  outputs->dir = out_dir;
  outputs->camera_id = camera.id;
  outputs->frames = DetectFrames(files, camera, options);
  const std::vector<FrameDetections>& frames = outputs->frames;
  Tracker tracker(camera.id, options.tracker);
  for (const FrameDetections& f : frames) {
    tracker.AddFrame(f.frame_index, f.t_s, f.detections);
    summary.detections += static_cast<long long>(f.detections.size());
  }
  outputs->tracks = tracker.Tracks();
  const std::vector<Track>& tracks = outputs->tracks;
  if (tracks.empty() && summary.detections > 0) {
    // Say why, and what to change, rather than a silent "0 tracks".
    const TrackerOptions& t = options.tracker;
    std::cerr << "irtrack: warning: camera " << camera.id << ": " << summary.detections << " detections in "
              << frames.size() << " frames but no track: a track needs " << t.confirm_hits
              << " detections within " << t.confirm_window_frames << " frames (--confirm-hits, "
              << "--confirm-window-frames), each within the gate of its prediction (--gate-chi2 " << t.gate_chi2
              << "), and must move at least " << t.min_displacement_px << " px at " << t.min_speed_px_s
              << " px/s or more; a target seen in too few frames, or jumping more than its gate between them, "
              << "makes none\n";
  }
  BurnoutOptions burnout = options.burnout;
  if (!(burnout.integration_time_s > 0.0)) burnout.integration_time_s = camera.integration_time_s;
  summary.burnout = EstimateBurnout(tracks, burnout);
  outputs->burnout = summary.burnout;
  summary.frames = static_cast<long long>(frames.size());
  summary.tracks = static_cast<long long>(tracks.size());
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

CameraDescription WithOverrides(CameraDescription camera, const DetectRunOptions& options) {
  if (options.psf_sigma_px > 0.0) camera.psf_sigma_px = options.psf_sigma_px;
  if (options.gain_e_per_dn > 0.0) camera.gain_e_per_dn = options.gain_e_per_dn;
  if (!(camera.psf_sigma_px > 0.0)) {
    throw ConfigError("camera " + camera.id +
                      ": psf_sigma_px is unknown (no sensor block): give --psf-sigma-px");
  }
  return camera;
}

}  // namespace

void DetectRunOptions::Validate() const {
  detect.Validate();
  tracker.Validate();
  burnout.Validate();
  if (threads < 0) throw ConfigError("--threads = " + std::to_string(threads) + " must be >= 0");
  if (!(std::isfinite(psf_sigma_px) && psf_sigma_px >= 0.0)) {
    throw ConfigError("--psf-sigma-px = " + FormatNumber(psf_sigma_px) + " must be positive");
  }
  if (!(std::isfinite(gain_e_per_dn) && gain_e_per_dn >= 0.0)) {
    throw ConfigError("--gain-e-per-dn = " + FormatNumber(gain_e_per_dn) + " must be positive");
  }
}

std::vector<CameraDescription> LoadCameras(const fs::path& cameras_yaml) {
  std::error_code ec;
  if (!fs::is_regular_file(cameras_yaml, ec)) {
    throw InputError(cameras_yaml.string() +
                     ": no such file (a dataset needs cameras.yaml; is this a dataset directory?)");
  }
  const ConfigReader root = ConfigReader::FromFile(cameras_yaml.string());
  root.Integer("schema_version", 1, 1);
  std::vector<CameraDescription> cameras;
  for (const ConfigReader& c : root.MapList("cameras")) {
    const CameraDescription cam = ParseCameraDescription(c);
    for (const CameraDescription& other : cameras) {
      if (other.id == cam.id) c.Fail("id", "= '" + cam.id + "' appears twice");
    }
    cameras.push_back(cam);
  }
  return cameras;
}

CameraDescription ParseCameraDescription(const ConfigReader& c) {
  CameraDescription cam;
  cam.id = c.String("id");
  CheckCameraId(c, cam.id);
  cam.width_px = static_cast<int>(c.Integer("width_px", 1, kMaxImageSidePx));
  cam.height_px = static_cast<int>(c.Integer("height_px", 1, kMaxImageSidePx));
  cam.frame_rate_hz = c.Number("frame_rate_hz", 1e-6, kMaxFrameRateHz);
  cam.first_frame_s = c.Number("first_frame_s", -kMaxTimeS, kMaxTimeS);
  cam.num_frames = c.IntegerOr("num_frames", 0, 0, std::numeric_limits<int>::max());
  if (c.Has("position_ecef_m") || c.Has("cam_from_ecef") || c.Has("fx_px") || c.Has("fy_px") || c.Has("cx_px") ||
      c.Has("cy_px")) {
    const std::vector<double> p = c.Numbers("position_ecef_m", 3, -1e10, 1e10);
    cam.position_ecef_m = Eigen::Vector3d(p[0], p[1], p[2]);
    cam.cam_from_ecef = c.RotationMatrix("cam_from_ecef");
    cam.fx_px = c.Number("fx_px", 1e-3, 1e9);
    cam.fy_px = c.Number("fy_px", 1e-3, 1e9);
    cam.cx_px = c.Number("cx_px", -1e6, 1e6);
    cam.cy_px = c.Number("cy_px", -1e6, 1e6);
    cam.has_pose = true;
  }
  if (const auto sensor = c.OptionalMap("sensor")) {
    cam.has_sensor = true;
    cam.psf_sigma_px = sensor->Number("psf_sigma_px", 1e-3, 100.0);
    cam.gain_e_per_dn = sensor->Number("gain_e_per_dn", 1e-6, 1e6);
    cam.read_noise_e = sensor->NumberOr("read_noise_e", 0.0, 0.0, 1e6);
    cam.integration_time_s = sensor->NumberOr("integration_time_s", 0.0, 0.0, 1e4);
    const double bias = sensor->NumberOr("bias_dn", 0.0, 0.0, 65535.0);
    const int bits = static_cast<int>(sensor->IntegerOr("adc_bits", 16, 1, 16));
    const double full_well = sensor->NumberOr("full_well_e", 0.0, 0.0, 1e12);
    cam.saturation_dn = sensor->NumberOr("saturation_dn",
                                         SaturationDn(bias, full_well, cam.gain_e_per_dn, bits),
                                         1.0, 65535.0);
  }
  return cam;
}

CameraDescription LoadCameraYaml(const fs::path& camera_yaml) {
  return ParseCameraYaml(ConfigReader::FromFile(camera_yaml.string()));
}

CameraDescription ParseCameraYaml(const ConfigReader& c) {
  c.Integer("schema_version", 1, 1);
  CameraDescription cam;
  cam.id = c.StringOr("id", "camera");
  CheckCameraId(c, cam.id);
  cam.width_px = static_cast<int>(c.Integer("width_px", 1, kMaxImageSidePx));
  cam.height_px = static_cast<int>(c.Integer("height_px", 1, kMaxImageSidePx));
  cam.frame_rate_hz = c.Number("frame_rate_hz", 1e-6, kMaxFrameRateHz);
  cam.first_frame_s = c.NumberOr("first_frame_s", 0.0, -kMaxTimeS, kMaxTimeS);
  cam.psf_sigma_px = c.Number("psf_sigma_px", 1e-3, 100.0);
  cam.gain_e_per_dn = c.NumberOr("gain_e_per_dn", 0.0, 0.0, 1e6);
  cam.read_noise_e = c.NumberOr("read_noise_e", 0.0, 0.0, 1e6);
  cam.saturation_dn = c.NumberOr("saturation_dn", 65535.0, 1.0, 65535.0);
  cam.integration_time_s = c.NumberOr("integration_time_s", 0.0, 0.0, 1e4);
  c.RejectUnknownKeys();
  return cam;
}

FrameInfo MakeFrameInfo(const CameraDescription& camera, long long frame_index,
                        std::optional<double> t_s) {
  FrameInfo info;
  info.camera_id = camera.id;
  info.frame_index = frame_index;
  info.t_s = t_s ? *t_s : camera.FrameTime(frame_index);
  info.psf_sigma_px = camera.psf_sigma_px;
  info.gain_e_per_dn = camera.gain_e_per_dn;
  info.saturation_dn = camera.saturation_dn;
  return info;
}

std::vector<FrameDetections> DetectFrames(const std::vector<FrameFile>& files,
                                          const CameraDescription& camera,
                                          const DetectRunOptions& options) {
  options.Validate();
  const size_t n = files.size();
  std::vector<FrameDetections> results(n);
  unsigned threads = static_cast<unsigned>(ResolveThreads(options.threads));
  threads = static_cast<unsigned>(std::min<size_t>(threads, std::max<size_t>(1, n)));
  std::atomic<size_t> next{0};
  std::atomic<long long> done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  Progress progress("detect " + camera.id, static_cast<long long>(n), !options.quiet);
  const cv::Mat1b limb = LimbExclusionMask(camera, options.detect.limb_exclusion_px);
  auto worker = [&]() {
    try {
      CentroidDetector detector(options.detect);
      for (size_t i = next++; i < n && !failed; i = next++) {
        const FrameFile& file = files[i];
        LoadedFrame frame = ReadFrame(file);
        if (frame.image.cols != camera.width_px || frame.image.rows != camera.height_px) {
          throw InputError(file.path.string() + ": image is " + std::to_string(frame.image.cols) +
                           "x" + std::to_string(frame.image.rows) + ", camera " + camera.id +
                           " is " + std::to_string(camera.width_px) + "x" +
                           std::to_string(camera.height_px));
        }
        FrameInfo info = MakeFrameInfo(camera, file.index, frame.t_s);
        info.exclusion_mask = &limb;
        results[i].frame_index = file.index;
        results[i].t_s = info.t_s;
        results[i].detections = detector.Detect(frame.image, info);
        progress.Update(++done);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  StartThreads(static_cast<int>(threads), worker, [&] { failed = true; }, &pool);
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return results;
}

std::vector<CameraDetectSummary> DetectDataset(const fs::path& dataset_dir,
                                               const DetectRunOptions& options) {
  options.Validate();
  std::error_code ec;
  if (!fs::is_directory(dataset_dir, ec)) {
    throw InputError(dataset_dir.string() + ": dataset directory does not exist");
  }
  const std::vector<CameraDescription> cameras = LoadCameras(dataset_dir / "cameras.yaml");
  for (const std::string& wanted : options.cameras) {
    if (std::none_of(cameras.begin(), cameras.end(),
                     [&](const CameraDescription& c) { return c.id == wanted; })) {
      throw ConfigError("--camera " + wanted + ": no such camera in " +
                        (dataset_dir / "cameras.yaml").string());
    }
  }
  // Every camera's frames are listed before any is detected, and nothing is
  // written until every camera has succeeded: a failure leaves no camera's
  // outputs half-updated (issue 21).
  std::vector<std::pair<CameraDescription, std::vector<FrameFile>>> work;
  for (const CameraDescription& described : cameras) {
    if (!options.cameras.empty() &&
        std::find(options.cameras.begin(), options.cameras.end(), described.id) ==
            options.cameras.end()) {
      continue;
    }
    const CameraDescription camera = WithOverrides(described, options);
    work.emplace_back(camera, ListFrames(dataset_dir / camera.id / "frames", options.format));
  }
  std::vector<CameraDetectSummary> summaries;
  std::vector<CameraOutputs> outputs(work.size());
  for (size_t i = 0; i < work.size(); ++i) {
    summaries.push_back(RunCamera(work[i].second, work[i].first, dataset_dir / work[i].first.id, options, &outputs[i]));
  }
  for (const CameraOutputs& out : outputs) out.Write();
  return summaries;
}

CameraDetectSummary DetectFrameDirectory(const fs::path& frames_dir,
                                         const CameraDescription& camera, const fs::path& out_dir,
                                         const DetectRunOptions& options) {
  options.Validate();
  const CameraDescription cam = WithOverrides(camera, options);
  const std::vector<FrameFile> files = ListFrames(frames_dir, options.format);
  CameraOutputs outputs;
  const CameraDetectSummary summary = RunCamera(files, cam, out_dir, options, &outputs);
  outputs.Write();
  return summary;
}

std::string DetectionsCsv(const std::vector<FrameDetections>& frames) {
  CsvWriter csv(kDetectionColumns);
  for (const FrameDetections& f : frames) {
    for (const Detection& d : f.detections) {
      csv.Add(static_cast<long long>(d.frame_index))
          .Add(d.t_s, kCsvDigits)
          .Add(d.pixel.x(), kCsvDigits)
          .Add(d.pixel.y(), kCsvDigits)
          .Add(std::sqrt(d.pixel_covariance(0, 0)))
          .Add(std::sqrt(d.pixel_covariance(1, 1)))
          .Add(d.pixel_covariance(0, 1))
          .Add(d.flux_e)
          .Add(d.snr)
          .Add(static_cast<long long>(d.flags))
          .Add(d.plume_axis_px.x())
          .Add(d.plume_axis_px.y());
      csv.EndRow();
    }
  }
  return csv.text();
}

std::string TracksCsv(const std::vector<Track>& tracks) {
  CsvWriter csv(kTrackColumns);
  for (const Track& t : tracks) {
    for (const Detection& d : t.detections) {
      csv.Add(t.track_id)
          .Add(static_cast<long long>(d.frame_index))
          .Add(d.t_s, kCsvDigits)
          .Add(d.pixel.x(), kCsvDigits)
          .Add(d.pixel.y(), kCsvDigits)
          .Add(std::sqrt(d.pixel_covariance(0, 0)))
          .Add(std::sqrt(d.pixel_covariance(1, 1)))
          .Add(d.pixel_covariance(0, 1))
          .Add(d.flux_e)
          .Add(d.snr)
          .Add(d.plume_axis_px.x())
          .Add(d.plume_axis_px.y());
      csv.EndRow();
    }
  }
  return csv.text();
}

std::string BurnoutYaml(const std::string& camera_id, const BurnoutEstimate& b) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "schema_version" << YAML::Value << 1;
  out << YAML::Key << "camera_id" << YAML::Value << camera_id;
  out << YAML::Key << "found" << YAML::Value << b.found;
  out << YAML::Key << "method" << YAML::Value << b.method;
  out << YAML::Comment("subframe_flux: the step timed inside the frames from their fluxes; "
                       "log_flux_step: step fit of log10 flux; track_end: end of the target's "
                       "track (a bound); none: no estimate");
  if (b.found) {
    out << YAML::Key << "t_s" << YAML::Value << b.t_s;
    out << YAML::Key << "sigma_s" << YAML::Value << b.sigma_s;
    out << YAML::Key << "last_bright_frame" << YAML::Value << b.last_bright_frame;
    out << YAML::Key << "first_dim_frame" << YAML::Value << b.first_dim_frame;
    if (b.method == "log_flux_step" || b.method == "subframe_flux") {
      out << YAML::Key << "drop_log10" << YAML::Value << b.drop_log10;
      out << YAML::Key << "level_before_log10_e" << YAML::Value << b.level_before_log10_e;
      out << YAML::Key << "level_after_log10_e" << YAML::Value << b.level_after_log10_e;
    }
  }
  out << YAML::Key << "track_ids" << YAML::Value << YAML::Flow << b.track_ids;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

namespace {

// The columns frame,t_s,u_px,v_px,sigma_u_px,sigma_v_px,cov_uv_px2,flux_e,snr
// of one row (col[0..8] their indices), shared by detections.csv and
// tracks.csv. A covariance that is not positive definite is an InputError
// naming the file and line: the estimator whitens with it.
Detection ReadDetectionRow(const CsvTable& table, size_t r, const size_t* col, const std::string& camera_id) {
  Detection d;
  d.camera_id = camera_id;
  d.frame_index = table.Integer(r, col[0]);
  d.t_s = table.Number(r, col[1]);
  d.pixel = Eigen::Vector2d(table.Number(r, col[2]), table.Number(r, col[3]));
  const double su = table.Number(r, col[4]), sv = table.Number(r, col[5]);
  const double cuv = table.Number(r, col[6]);
  d.pixel_covariance << su * su, cuv, cuv, sv * sv;
  if (!(su > 0.0 && sv > 0.0 && d.pixel_covariance.determinant() > 0.0)) {
    throw InputError(table.name() + ":" + std::to_string(r + 2) +
                     ": sigma_u_px, sigma_v_px and cov_uv_px2 must form a positive-definite covariance");
  }
  d.flux_e = table.Number(r, col[7]);
  d.snr = table.Number(r, col[8]);
  return d;
}

// The columns of `names` in the table; an optional one it lacks gets
// kMissing (older files).
constexpr size_t kMissing = static_cast<size_t>(-1);
std::vector<size_t> Columns(const CsvTable& table, const std::vector<std::string>& names) {
  std::vector<size_t> col;
  for (const std::string& name : names) {
    const bool optional =
        std::find(kOptionalColumns.begin(), kOptionalColumns.end(), name) != kOptionalColumns.end();
    col.push_back(optional && !table.HasColumn(name) ? kMissing : table.Column(name));
  }
  return col;
}

// The plume axis of a row (columns au, av), zero without them.
Eigen::Vector2d ReadPlumeAxis(const CsvTable& table, size_t r, size_t au, size_t av) {
  if (au == kMissing || av == kMissing) return Eigen::Vector2d::Zero();
  return Eigen::Vector2d(table.Number(r, au), table.Number(r, av));
}

}  // namespace

std::vector<Detection> ReadDetectionsCsv(const fs::path& path, const std::string& camera_id) {
  const CsvTable table = CsvTable::Read(path);
  const std::vector<size_t> col = Columns(table, kDetectionColumns);
  std::vector<Detection> out;
  for (size_t r = 0; r < table.rows(); ++r) {
    Detection d = ReadDetectionRow(table, r, col.data(), camera_id);
    d.flags = static_cast<std::uint32_t>(table.Integer(r, col[9]));
    d.plume_axis_px = ReadPlumeAxis(table, r, col[10], col[11]);
    out.push_back(d);
  }
  return out;
}

std::vector<Track> ReadTracksCsv(const fs::path& path, const std::string& camera_id) {
  const CsvTable table = CsvTable::Read(path);
  const std::vector<size_t> col = Columns(table, kTrackColumns);
  std::vector<Track> out;
  for (size_t r = 0; r < table.rows(); ++r) {
    const int id = static_cast<int>(table.Integer(r, col[0]));
    if (out.empty() || out.back().track_id != id) {
      out.push_back(Track{id, camera_id, {}});
    }
    Detection d = ReadDetectionRow(table, r, col.data() + 1, camera_id);
    d.plume_axis_px = ReadPlumeAxis(table, r, col[10], col[11]);
    out.back().detections.push_back(d);
  }
  return out;
}

BurnoutEstimate ReadBurnoutYaml(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path.string() + ": no such file");
  const ConfigReader c = ConfigReader::FromFile(path.string());
  c.Integer("schema_version", 1, 1);
  c.String("camera_id");
  BurnoutEstimate b;
  b.found = c.Bool("found");
  b.method = c.Choice("method", {"subframe_flux", "log_flux_step", "track_end", "none"});
  if (b.found) {
    b.t_s = c.Number("t_s", -kMaxTimeS, kMaxTimeS);
    b.sigma_s = c.Number("sigma_s", 0.0, kMaxTimeS);
    b.last_bright_frame = c.Integer("last_bright_frame", -1, std::numeric_limits<int>::max());
    b.first_dim_frame = c.Integer("first_dim_frame", -1, std::numeric_limits<int>::max());
    b.drop_log10 = c.NumberOr("drop_log10", 0.0, 0.0, 100.0);
    b.level_before_log10_e = c.NumberOr("level_before_log10_e", 0.0, -100.0, 100.0);
    b.level_after_log10_e = c.NumberOr("level_after_log10_e", 0.0, -100.0, 100.0);
  }
  return b;
}

std::string FormatSummary(const CameraDetectSummary& s) {
  std::ostringstream out;
  out << "camera " << s.camera_id << ": " << s.frames << " frames";
  if (!s.missing_frames.empty()) out << " (" << s.missing_frames.size() << " missing)";
  out << ", " << s.detections << " detections, " << s.tracks << " tracks, burn-out ";
  if (s.burnout.found) {
    char text[96];
    std::snprintf(text, sizeof(text), "%.3f +- %.3f s (%s)", s.burnout.t_s, s.burnout.sigma_s,
                  s.burnout.method.c_str());
    out << text;
  } else {
    out << "not found";
  }
  char wall[64];
  std::snprintf(wall, sizeof(wall), ", %.1f s", s.wall_s);
  out << wall;
  return out.str();
}

}  // namespace irtrack::detect
