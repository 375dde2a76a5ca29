// SPDX-License-Identifier: MIT
// The whole image-to-impact pipeline in one process: simulate, render each
// frame, detect it at once (frames stream from the renderer to the detector
// without touching the disk and are never all held), track, find the
// burn-out, estimate with each method, evaluate against the truth.
//
// Frames are rendered and detected by `threads` workers, each with its own
// detector and frame buffer; a frame's detections are kept (a few per
// frame), its pixels are not. Tracking, the burn-out and the estimate then
// run on the detections. Memory is flat in the number of frames.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "apps/scenario_file.h"
#include "core/detection.h"
#include "detect/burnout.h"
#include "detect/dataset_io.h"
#include "estimate/boost_run.h"
#include "estimate/estimation_run.h"
#include "estimate/evaluation/report.h"
#include "sim/flight.h"
#include "sim/satellite_camera.h"

namespace irtrack::apps {

struct PipelineOptions {
  int threads = 0;                        // 0: all hardware threads
  bool progress = false;                  // progress bar on stderr
  std::string window;                     // overrides the scenario's estimate.window when set
  std::vector<std::string> methods = {"subpixel", "paper"};
  // The boost-phase fit (estimate/boost_run.h) beside the ballistic ones.
  bool boost = true;
  // Frames of every `save_every`-th frame written under out_dir when set.
  std::filesystem::path save_frames_dir;
  long long save_every = 1;
};

struct CameraOutcome {
  std::string camera_id;
  long long frames = 0;
  long long detections = 0;
  std::vector<Track> tracks;
  detect::BurnoutEstimate burnout;
};

struct StageTimes {
  double simulate_s = 0.0;
  double render_detect_s = 0.0;  // wall
  double render_cpu_s = 0.0;     // summed over workers
  double detect_cpu_s = 0.0;
  double track_s = 0.0;
  double estimate_s = 0.0;
  double evaluate_s = 0.0;
  double total_s = 0.0;
  long long frames = 0;
};

struct RunResult {
  sim::TruthTrajectory truth;
  std::vector<sim::SatelliteCamera> cameras;
  std::vector<CameraOutcome> per_camera;
  std::vector<std::vector<Detection>> detections;  // per camera, all frames in order
  estimate::BurnoutEstimate burnout;               // combined over cameras
  std::vector<estimate::EstimationResult> results;  // one per method
  std::vector<estimate::Report> reports;
  // The boost fit and its report (when PipelineOptions::boost).
  std::optional<estimate::BoostRunResult> boost;
  std::optional<estimate::Report> boost_report;
  StageTimes times;
};

RunResult RunPipeline(const ScenarioFile& scenario, const PipelineOptions& options);

// The detector's static description of a camera: exactly what a dataset's
// cameras.yaml entry gives it (pose, intrinsics, frame timing and, when
// `sensor` is not null, the renderer's sensor block; never the truth).
// `where` names it in errors. Used by the pipeline and the Python package.
detect::CameraDescription DescribeCamera(const sim::SatelliteCamera& camera, const YAML::Node& sensor,
                                         const std::string& where);

// Writes a finished run as a dataset-like directory: the simulate files,
// each camera's detections.csv, tracks.csv and burnout.yaml, estimate.yaml
// (subpixel) and estimate_paper.yaml, estimate_boost.yaml (with
// estimate_boost_observations.csv), report.yaml (with its boost: section
// when the subpixel method ran) and report_paper.yaml, beside each usable
// estimate its trajectory and ellipse exports (apps/estimate_exports.h),
// and run_summary.txt (the printed table).
void WriteRun(const std::filesystem::path& dir, const ScenarioFile& scenario, const RunResult& run,
              const std::string& summary_text);

// The text `irtrack run` prints: stage times and the Table III comparison.
std::string RunSummaryText(const ScenarioFile& scenario, const RunResult& run);

}  // namespace irtrack::apps
