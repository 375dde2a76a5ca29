// SPDX-License-Identifier: MIT
// `irtrack detect`: datasets in, detections / tracks / burn-out out.
//
// Input (the renderer's dataset, issue 3): DATASET_DIR/cameras.yaml and per
// camera DATASET_DIR/<id>/frames/<frame>.png|.fits. From cameras.yaml the
// detector reads only the static description it needs (id, image size,
// frame timing, the optional sensor block, and the optional pose and
// intrinsics, which say where the Earth's limb is: LimbExclusionMask);
// everything else is ignored: the detector never sees the truth.
// A frame's time is first_frame_s + frame / frame_rate_hz (computed, never
// accumulated) unless its FITS header has T_S.
// Output per camera, each written atomically:
//   detections.csv  frame,t_s,u_px,v_px,sigma_u_px,sigma_v_px,cov_uv_px2,flux_e,snr,flags,
//                   plume_axis_u_px,plume_axis_v_px
//   tracks.csv      track_id,frame,t_s,u_px,v_px,sigma_u_px,sigma_v_px,cov_uv_px2,flux_e,snr,
//                   plume_axis_u_px,plume_axis_v_px
//   (every column, unit and frame: docs/formats.md)
//   burnout.yaml    the burn-out time, its 1-sigma and how it was found
// Units: px (pixel convention of docs/design.md), s, e- (DN when the gain is
// unknown). Frames are detected in parallel; the output order is by frame
// and does not depend on the thread count.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/config_reader.h"
#include "core/detection.h"
#include "detect/burnout.h"
#include "detect/centroid_detector.h"
#include "detect/frame_io.h"
#include "detect/tracker.h"

namespace irtrack::detect {

// What the detector may know about a camera.
struct CameraDescription {
  std::string id;
  int width_px = 0;
  int height_px = 0;
  double frame_rate_hz = 0.0;   // [Hz]
  double first_frame_s = 0.0;   // [s] time of frame 0
  long long num_frames = 0;     // 0 = unknown
  double psf_sigma_px = 0.0;    // [px]; 0 = unknown (must then be given)
  double gain_e_per_dn = 0.0;   // [e-/DN]; 0 = unknown
  double read_noise_e = 0.0;    // [e-]; 0 = unknown (the detector measures noise)
  double saturation_dn = 65535; // [DN] a pixel at or above is saturated
  double integration_time_s = 0.0;  // [s] exposure of a frame; 0 = unknown
  bool has_sensor = false;      // the renderer's sensor block was present
  // The camera's pose and pinhole intrinsics (cameras.yaml position_ecef_m,
  // cam_from_ecef, fx_px, fy_px, cx_px, cy_px), when all are given: a
  // static description, used only to find the Earth's limb.
  bool has_pose = false;
  Eigen::Vector3d position_ecef_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cam_from_ecef = Eigen::Matrix3d::Identity();
  double fx_px = 0.0, fy_px = 0.0, cx_px = 0.0, cy_px = 0.0;

  // first_frame_s + frame / frame_rate_hz.
  double FrameTime(long long frame) const {
    return first_frame_s + static_cast<double>(frame) / frame_rate_hz;
  }
};

// Reads DATASET_DIR/cameras.yaml. Throws InputError if the file is missing,
// ConfigError (file:line: key) if a value is wrong.
std::vector<CameraDescription> LoadCameras(const std::filesystem::path& cameras_yaml);

// One entry of cameras.yaml's `cameras` list (id, width_px, height_px,
// frame_rate_hz, first_frame_s, optional num_frames and sensor block; other
// keys are ignored). Throws ConfigError naming the key.
CameraDescription ParseCameraDescription(const ConfigReader& entry);

// A small YAML for frames from elsewhere: top-level keys schema_version: 1,
// id (optional, default "camera"), width_px, height_px, frame_rate_hz,
// first_frame_s (default 0), psf_sigma_px, and optional gain_e_per_dn,
// read_noise_e, saturation_dn, integration_time_s. Unknown keys are errors.
CameraDescription LoadCameraYaml(const std::filesystem::path& camera_yaml);
// The same from a reader (the Python package's irtrack.Camera).
CameraDescription ParseCameraYaml(const ConfigReader& root);

// The FrameInfo of one frame (time from the FITS header when given).
FrameInfo MakeFrameInfo(const CameraDescription& camera, long long frame_index,
                        std::optional<double> t_s);

struct DetectRunOptions {
  DetectOptions detect;
  TrackerOptions tracker;
  BurnoutOptions burnout;
  FrameFormat format = FrameFormat::kAuto;
  int threads = 0;                 // 0 = all hardware threads
  bool quiet = false;              // no progress bar
  double psf_sigma_px = 0.0;       // [px] overrides the camera's when > 0
  double gain_e_per_dn = 0.0;      // [e-/DN] overrides the camera's when > 0
  std::vector<std::string> cameras;  // only these camera ids (empty = all)

  void Validate() const;
};

struct CameraDetectSummary {
  std::string camera_id;
  long long frames = 0;           // frames read
  std::vector<long long> missing_frames;
  long long detections = 0;
  long long tracks = 0;
  BurnoutEstimate burnout;
  double wall_s = 0.0;            // [s] detection wall time
};

// Detects every camera of a dataset and writes its files. Missing frames are
// a warning on stderr and a gap; a corrupt frame is an InputError naming it.
std::vector<CameraDetectSummary> DetectDataset(const std::filesystem::path& dataset_dir,
                                               const DetectRunOptions& options);

// One directory of frames from anywhere; writes the three files to out_dir
// (created if needed).
CameraDetectSummary DetectFrameDirectory(const std::filesystem::path& frames_dir,
                                         const CameraDescription& camera,
                                         const std::filesystem::path& out_dir,
                                         const DetectRunOptions& options);

// Per-frame detection of a list of frame files with `threads` workers, in
// frame order (exposed for the benchmark helper and tests).
std::vector<FrameDetections> DetectFrames(const std::vector<FrameFile>& files,
                                          const CameraDescription& camera,
                                          const DetectRunOptions& options);

// The file formats, also read back by `irtrack score` and the estimator.
std::string DetectionsCsv(const std::vector<FrameDetections>& frames);
std::string TracksCsv(const std::vector<Track>& tracks);
std::string BurnoutYaml(const std::string& camera_id, const BurnoutEstimate& burnout);
std::vector<Detection> ReadDetectionsCsv(const std::filesystem::path& path,
                                         const std::string& camera_id);
std::vector<Track> ReadTracksCsv(const std::filesystem::path& path, const std::string& camera_id);
BurnoutEstimate ReadBurnoutYaml(const std::filesystem::path& path);

// One-line summary for the terminal.
std::string FormatSummary(const CameraDetectSummary& summary);

}  // namespace irtrack::detect
