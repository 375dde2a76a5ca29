// SPDX-License-Identifier: MIT
// `irtrack score`: detections and tracks against the renderer's truth.
//
// Truth: DATASET_DIR/<camera>/truth.csv (frame, t_s, u_px, v_px,
// centroid_u_px, centroid_v_px, signal_e, background_e, peak_snr, in_fov,
// visible, phase). The reference position of a detection is the true
// intensity centroid (centroid_*), which for a point target is the body.
// A frame's target is matched to the nearest detection of that frame within
// match_gate_px; every other detection is a false alarm. Frames the dataset
// lacks (no frame file) are left out, not counted as misses.
//
// Figures per camera: detection probability (over frames with the target
// visible and in the field of view), false alarms per frame and per pixel,
// centroid bias and RMS per axis (overall, per phase, per truth peak_snr
// bin) and the Cramer-Rao bound of each case from the renderer's model
// (detect/cramer_rao.h with the sensor block's PSF sigma, read noise and the
// quantization noise gain^2/12, the truth's signal_e and background_e), the
// ratio RMS / CRLB (RMS over the root-mean-square bound), the normalized
// error (e^T C^-1 e / 2, ~1 when the reported covariances are honest),
// confirmed, true and false tracks (a track is true when most of its
// detections match the truth), and the burn-out time error against the
// first frame whose phase is not "boost". Extended (boost plume) detections
// are not point sources, so their CRLB is only indicative.
//
// When cameras.yaml gives a camera's pose, the Earth's limb band the
// detector excludes (LimbExclusionMask with limb_exclusion_px, the
// detector's default unless `irtrack detect` was given another) is known:
// visible frames whose true centroid falls in it are counted apart
// (limb_band), and detection_probability_outside_limb_band is the Pd over
// the other visible frames, the figure the detector answers for.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "detect/burnout.h"
#include "detect/centroid_detector.h"

namespace irtrack::detect {

struct ScoreOptions {
  double match_gate_px = 2.0;  // [px]
  // The detector's limb band half-width [px] (DetectOptions::limb_exclusion_px).
  int limb_exclusion_px = DetectOptions{}.limb_exclusion_px;
  // Edges of the truth peak_snr bins; the last bin is open.
  std::vector<double> snr_bin_edges = {0.0, 5.0, 8.0, 10.0, 20.0, 50.0, 100.0};
  // [s] after the burn-out, the window of the plume's tail-off (PlumeScore::tail).
  double tail_window_s = 10.0;

  void Validate() const;
};

struct CentroidStats {
  long long count = 0;
  double bias_u_px = 0.0;
  double bias_v_px = 0.0;
  double rms_u_px = 0.0;
  double rms_v_px = 0.0;
  double rms_px = 0.0;        // per-axis rms, sqrt(mean(eu^2 + ev^2) / 2)
  double crlb_px = 0.0;       // sqrt(mean((crlb_u^2 + crlb_v^2) / 2))
  double ratio = 0.0;         // rms_px / crlb_px
  double nees = 0.0;          // mean e^T C^-1 e / 2
};

struct SnrBinScore {
  double snr_min = 0.0;
  double snr_max = 0.0;       // +inf for the last bin
  long long visible = 0;
  long long detected = 0;
  double pd = 0.0;
  CentroidStats centroid;
};

struct PhaseScore {
  std::string phase;
  long long visible = 0;
  long long detected = 0;
  double pd = 0.0;
  CentroidStats centroid;
};

// The boost plume (issue 25): matched detections of the frames whose truth
// phase is boost, and of the plume's tail-off after cut-off.
struct PlumeScore {
  CentroidStats boost;            // every matched boost frame
  double normalized_rms_u = 0.0;  // sqrt(mean((e_u / sigma_u)^2)) over the boost frames
  double normalized_rms_v = 0.0;
  long long plume_fit = 0;        // of them, measured by the plume model (kFlagPlumeFit)
  long long saturated = 0;        // of them, with saturated pixels
  CentroidStats tail;             // matched frames within tail_window_s after the burn-out
  // Time from the burn-out to the last tail frame a true track holds [s].
  double tail_tracked_s = 0.0;
};

struct CameraScore {
  std::string camera_id;
  long long frames = 0;            // frames scored: in the truth and with a frame file
  long long frames_missing = 0;    // in the truth, but the dataset has no frame file
  long long visible = 0;
  long long detected = 0;
  double pd = 0.0;
  bool limb_band_known = false;    // cameras.yaml has the pose
  long long visible_in_limb_band = 0;
  long long detected_in_limb_band = 0;
  double pd_outside_limb_band = 0.0;
  long long false_alarms = 0;
  double false_alarms_per_frame = 0.0;
  double false_alarms_per_pixel = 0.0;
  CentroidStats centroid;          // all matched detections
  CentroidStats point_centroid;    // matched, not flagged extended/saturated/fit-failed
  std::vector<PhaseScore> phases;
  std::vector<SnrBinScore> snr_bins;
  long long tracks = 0;
  long long true_tracks = 0;
  long long false_tracks = 0;
  double track_coverage = 0.0;     // visible frames covered by true tracks
  bool burnout_truth_known = false;
  double burnout_truth_s = 0.0;
  // The truth's cut-off in the frame clock: the emission-time burn-out
  // (truth/ events) plus the light time of the frames around it (NaN when
  // the dataset has neither); else burnout_truth_s is the time of the
  // first non-boost frame (to a frame period).
  bool burnout_truth_exact = false;
  PlumeScore plume;
  BurnoutEstimate burnout;
  double burnout_error_s = 0.0;
  double burnout_error_frames = 0.0;
};

// Scores every camera of cameras.yaml that has a truth.csv. Throws
// InputError if a camera's detections.csv is missing ("run irtrack detect").
std::vector<CameraScore> ScoreDataset(const std::filesystem::path& dataset_dir,
                                      const ScoreOptions& options);

std::string ScoreReportYaml(const std::vector<CameraScore>& scores, const ScoreOptions& options);
std::string ScoreTable(const std::vector<CameraScore>& scores);

// ScoreDataset + writes DATASET_DIR/detection_report.yaml (atomically);
// returns the table.
std::string ScoreAndWriteReport(const std::filesystem::path& dataset_dir,
                                const ScoreOptions& options);

}  // namespace irtrack::detect
