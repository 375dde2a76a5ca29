// SPDX-License-Identifier: MIT
#include "apps/pipeline.h"

#include "apps/estimate_exports.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>
#include <thread>

#include <time.h>

#include "apps/dataset_inputs.h"
#include "core/error.h"
#include "core/threads.h"
#include "core/output_dir.h"
#include "core/units.h"
#include "detect/centroid_detector.h"
#include "detect/dataset_io.h"
#include "detect/limb_mask.h"
#include "detect/tracker.h"
#include "estimate/estimate_io.h"
#include "render/frame_renderer.h"
#include "render/png_encoder.h"
#include "render/progress.h"
#include "sim/truth_io.h"

namespace irtrack::apps {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

// CPU time of the calling thread [ns]: the per-frame costs are reported in
// CPU, so that workers sharing loaded cores do not inflate them.
long long ThreadCpuNs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<long long>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

}  // namespace

detect::CameraDescription DescribeCamera(const sim::SatelliteCamera& camera, const YAML::Node& sensor,
                                         const std::string& where) {
  YAML::Node entry;
  entry["id"] = camera.id;
  entry["width_px"] = camera.width_px;
  entry["height_px"] = camera.height_px;
  entry["frame_rate_hz"] = camera.frame_rate_hz;
  entry["first_frame_s"] = camera.first_frame_s;
  entry["num_frames"] = camera.num_frames;
  // The pose and intrinsics, as cameras.yaml has them: where the limb is.
  entry["position_ecef_m"] = std::vector<double>{camera.position_ecef.x(), camera.position_ecef.y(), camera.position_ecef.z()};
  for (int i = 0; i < 3; ++i) {
    entry["cam_from_ecef"].push_back(
        std::vector<double>{camera.cam_from_ecef(i, 0), camera.cam_from_ecef(i, 1), camera.cam_from_ecef(i, 2)});
  }
  entry["fx_px"] = camera.intrinsics[0];
  entry["fy_px"] = camera.intrinsics[1];
  entry["cx_px"] = camera.intrinsics[2];
  entry["cy_px"] = camera.intrinsics[3];
  if (sensor && !sensor.IsNull()) entry["sensor"] = sensor;
  return detect::ParseCameraDescription(ConfigReader(entry, "", where));
}

RunResult RunPipeline(const ScenarioFile& scenario, const PipelineOptions& options) {
  if (!scenario.render) {
    throw ConfigError(scenario.sim.file + ": render: is required but missing (irtrack run renders the frames)");
  }
  const auto t_start = Clock::now();
  RunResult run;
  run.truth = sim::SimulateScenario(scenario.sim);
  run.cameras = sim::BuildCameras(scenario.sim, run.truth);
  run.times.simulate_s = Seconds(t_start);

  const render::FrameRenderer renderer(*scenario.render, scenario.sim, run.truth, run.cameras);
  const detect::DetectOptions detect_options;
  const detect::TrackerOptions tracker_options;
  const detect::BurnoutOptions burnout_options;
  detect_options.Validate();

  std::vector<detect::CameraDescription> descriptions;
  for (size_t c = 0; c < run.cameras.size(); ++c) descriptions.push_back(DescribeCamera(renderer.camera(c), renderer.SensorYaml(c), "cameras[" + std::to_string(c) + "] (in-process)"));
  std::vector<cv::Mat1b> limb_masks;
  for (const detect::CameraDescription& d : descriptions) {
    limb_masks.push_back(detect::LimbExclusionMask(d, detect_options.limb_exclusion_px));
  }
  // Work items: (camera, frame), all cameras interleaved by time so that a
  // run's progress is even across cameras.
  std::vector<std::pair<size_t, long long>> work;
  run.detections.resize(run.cameras.size());
  std::vector<std::vector<std::vector<Detection>>> per_frame(run.cameras.size());
  for (size_t c = 0; c < run.cameras.size(); ++c) {
    per_frame[c].resize(static_cast<size_t>(run.cameras[c].num_frames));
    for (long long k = 0; k < run.cameras[c].num_frames; ++k) work.emplace_back(c, k);
  }
  std::stable_sort(work.begin(), work.end(), [&](const auto& a, const auto& b) {
    return run.cameras[a.first].FrameTime(a.second) < run.cameras[b.first].FrameTime(b.second);
  });
  if (!options.save_frames_dir.empty()) {
    for (const sim::SatelliteCamera& camera : run.cameras) {
      fs::create_directories(options.save_frames_dir / camera.id / "frames");
    }
  }

  const int threads = ResolveThreads(options.threads);
  std::atomic<size_t> next{0};
  std::atomic<long long> done{0};
  std::atomic<long long> render_ns{0}, detect_ns{0};
  std::mutex error_mutex;
  std::string first_error;
  render::ProgressBar progress("render+detect", static_cast<long long>(work.size()), options.progress);
  const auto t_frames = Clock::now();
  auto worker = [&]() {
    detect::CentroidDetector detector(detect_options);
    cv::Mat1w pixels;
    try {
      while (true) {
        const size_t i = next.fetch_add(1);
        if (i >= work.size()) break;
        const auto [c, k] = work[i];
        const long long t0 = ThreadCpuNs();
        renderer.RenderInto(c, k, &pixels);
        const long long t1 = ThreadCpuNs();
        detect::FrameInfo info = detect::MakeFrameInfo(descriptions[c], k, run.cameras[c].FrameTime(k));
        info.exclusion_mask = &limb_masks[c];
        per_frame[c][static_cast<size_t>(k)] = detector.Detect(pixels, info);
        const long long t2 = ThreadCpuNs();
        render_ns += t1 - t0;
        detect_ns += t2 - t1;
        if (!options.save_frames_dir.empty() && k % options.save_every == 0) {
          char name[32];
          std::snprintf(name, sizeof(name), "%06lld.png", k);
          const fs::path path = options.save_frames_dir / run.cameras[c].id / "frames" / name;
          thread_local std::vector<std::uint8_t> png;
          render::EncodePng16(pixels, render::kDefaultPngCompression, &png);
          WriteFile(path, png.data(), png.size());
        }
        const long long d = ++done;
        if (d % 64 == 0) progress.Update(d);
      }
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (first_error.empty()) first_error = e.what();
      next = work.size();  // stop the others
    }
  };
  // The workers are the parallelism: OpenCV's own thread pool inside each
  // would only oversubscribe the cores.
  cv::setNumThreads(1);
  std::vector<std::thread> pool;
  StartThreads(threads, worker, [&] { next = work.size(); }, &pool);
  for (std::thread& t : pool) t.join();
  progress.Finish();
  if (!first_error.empty()) throw RuntimeFailure("render+detect failed: " + first_error);
  run.times.render_detect_s = Seconds(t_frames);
  run.times.render_cpu_s = static_cast<double>(render_ns.load()) * 1e-9;
  run.times.detect_cpu_s = static_cast<double>(detect_ns.load()) * 1e-9;
  run.times.frames = static_cast<long long>(work.size());

  // Tracks and burn-out per camera.
  const auto t_track = Clock::now();
  std::vector<CameraBurnout> burnouts;
  std::vector<Track> all_tracks;
  for (size_t c = 0; c < run.cameras.size(); ++c) {
    CameraOutcome outcome;
    outcome.camera_id = run.cameras[c].id;
    outcome.frames = run.cameras[c].num_frames;
    detect::Tracker tracker(run.cameras[c].id, tracker_options);
    for (long long k = 0; k < run.cameras[c].num_frames; ++k) {
      const std::vector<Detection>& d = per_frame[c][static_cast<size_t>(k)];
      outcome.detections += static_cast<long long>(d.size());
      tracker.AddFrame(k, run.cameras[c].FrameTime(k), d);
      for (const Detection& det : d) run.detections[c].push_back(det);
    }
    outcome.tracks = tracker.Tracks();
    // The cut-off timed inside its frame needs the exposure (as irtrack
    // detect takes it from cameras.yaml).
    detect::BurnoutOptions camera_burnout = burnout_options;
    if (!(camera_burnout.integration_time_s > 0.0)) {
      camera_burnout.integration_time_s = descriptions[c].integration_time_s;
    }
    outcome.burnout = detect::EstimateBurnout(outcome.tracks, camera_burnout);
    if (outcome.burnout.found) {
      const bool drop = outcome.burnout.method == "log_flux_step" || outcome.burnout.method == "subframe_flux";
      burnouts.push_back({{outcome.burnout.t_s, outcome.burnout.sigma_s}, drop});
    }
    for (const Track& t : outcome.tracks) all_tracks.push_back(t);
    run.per_camera.push_back(std::move(outcome));
  }
  run.times.track_s = Seconds(t_track);
  if (burnouts.empty()) {
    throw RuntimeFailure("no camera shows a burn-out (no plume drop or track end): cannot start the ballistic phase");
  }
  run.burnout = CombineBurnouts(burnouts);

  estimate::EstimationConfig config = scenario.estimate;
  if (!options.window.empty()) config.window = estimate::WindowOptions::Parse(options.window, "--window");
  const auto t_est = Clock::now();
  for (const std::string& method : options.methods) {
    run.results.push_back(estimate::RunEstimation(all_tracks, run.cameras, run.burnout, config, scenario.sim, method));
  }
  if (options.boost) {
    run.boost = estimate::RunBoostEstimation(all_tracks, run.cameras, run.burnout, config, scenario.sim);
  }
  run.times.estimate_s = Seconds(t_est);
  const auto t_eval = Clock::now();
  if (run.boost) run.boost_report = estimate::MakeBoostReport(run.truth, *run.boost);
  // The bound of every method is that of the detections it was given.
  for (const estimate::EstimationResult& r : run.results) {
    const std::vector<estimate::Observation> crlb_observations =
        estimate::SelectObservations(all_tracks, run.cameras, r.window_begin_s, r.window_end_s);
    run.reports.push_back(estimate::MakeReport(run.truth, r, crlb_observations));
  }
  run.times.evaluate_s = Seconds(t_eval);
  run.times.total_s = Seconds(t_start);
  return run;
}

std::string RunSummaryText(const ScenarioFile& scenario, const RunResult& run) {
  std::ostringstream out;
  out << sim::SimulationSummary(scenario.sim, run.truth, run.cameras);
  for (const CameraOutcome& c : run.per_camera) {
    out << "  detect " << c.camera_id << ": " << c.detections << " detections in " << c.frames << " frames, "
        << c.tracks.size() << " track(s), burn-out "
        << (c.burnout.found ? std::to_string(c.burnout.t_s) + " +/- " + std::to_string(c.burnout.sigma_s) + " s (" +
                                  c.burnout.method + ")"
                            : std::string("not found"))
        << "\n";
  }
  const StageTimes& t = run.times;
  char line[512];
  std::snprintf(line, sizeof(line),
                "  time: simulate %.2f s, render+detect %.2f s wall for %lld frames (%.2f ms render + %.2f ms detect "
                "per frame, CPU), track %.2f s, estimate %.2f s, evaluate %.2f s, total %.2f s\n",
                t.simulate_s, t.render_detect_s, t.frames, 1e3 * t.render_cpu_s / std::max<long long>(1, t.frames),
                1e3 * t.detect_cpu_s / std::max<long long>(1, t.frames), t.track_s, t.estimate_s, t.evaluate_s,
                t.total_s);
  if (run.boost) out << estimate::BoostSummaryText(*run.boost);
  out << line << "\n";
  out << "Table III (errors at the epoch, detected burn-out + margin; ECEF; boost: the burn-out state at its cut-off):\n";
  std::vector<estimate::Report> reports = run.reports;
  if (run.boost_report) reports.push_back(*run.boost_report);
  out << estimate::ReportTable(reports, /*with_paper_column=*/true);
  return out.str();
}

void WriteRun(const fs::path& dir, const ScenarioFile& scenario, const RunResult& run,
              const std::string& summary_text) {
  std::vector<YAML::Node> no_extra;
  sim::WriteSimulation(dir, scenario.sim, run.truth, run.cameras, no_extra);
  for (size_t c = 0; c < run.cameras.size(); ++c) {
    const CameraOutcome& o = run.per_camera[c];
    const fs::path cam_dir = dir / o.camera_id;
    fs::create_directories(cam_dir);
    std::vector<detect::FrameDetections> frames;
    for (const Detection& d : run.detections[c]) {
      if (frames.empty() || frames.back().frame_index != d.frame_index) {
        frames.push_back({d.frame_index, d.t_s, {}});
      }
      frames.back().detections.push_back(d);
    }
    WriteFileAtomically(cam_dir / "detections.csv", detect::DetectionsCsv(frames));
    WriteFileAtomically(cam_dir / "tracks.csv", detect::TracksCsv(o.tracks));
    WriteFileAtomically(cam_dir / "burnout.yaml", detect::BurnoutYaml(o.camera_id, o.burnout));
  }
  for (size_t i = 0; i < run.results.size(); ++i) {
    const std::string suffix = run.results[i].method == "paper" ? "_paper" : "";
    const fs::path estimate_path = dir / ("estimate" + suffix + ".yaml");
    WriteFileAtomically(estimate_path, estimate::EstimateYaml(run.results[i]));
    WriteFileAtomically(ObservationsPathFor(estimate_path), estimate::ObservationsCsv(run.results[i]));
    WriteEstimateExports(estimate_path, scenario, run.results[i]);
    const bool with_boost = suffix.empty() && run.boost_report.has_value();
    WriteFileAtomically(dir / ("report" + suffix + ".yaml"),
                        estimate::ReportYaml(run.reports[i], with_boost ? &*run.boost_report : nullptr));
  }
  if (run.boost) {
    WriteFileAtomically(dir / "estimate_boost.yaml", estimate::BoostYaml(*run.boost));
    WriteFileAtomically(ObservationsPathFor(dir / "estimate_boost.yaml"), estimate::BoostObservationsCsv(*run.boost));
    WriteBoostExports(dir / "estimate_boost.yaml", scenario, *run.boost);
  }
  WriteFileAtomically(dir / "run_summary.txt", summary_text);
}

}  // namespace irtrack::apps
