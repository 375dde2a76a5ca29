// SPDX-License-Identifier: MIT
// irtrack detect DATASET_DIR            (a dataset written by irtrack render)
// irtrack detect --frames DIR --out DIR (frames from anywhere; camera from
//                --camera-yaml FILE or from --frame-rate-hz, --psf-sigma-px, ...)
// irtrack score DATASET_DIR
#include "apps/detect_command.h"

#include "apps/commands.h"

#include <iostream>
#include <memory>

#include "core/error.h"
#include "core/threads.h"
#include "detect/dataset_io.h"
#include "detect/scoring.h"

namespace irtrack::apps {

void AddDetectCommands(CLI::App& app) {
  struct DetectArgs {
    std::string dataset;
    std::string frames;
    std::string out;
    std::string camera_yaml;
    std::string format = "auto";
    std::vector<std::string> cameras;
    int threads = 0;
    bool quiet = false;
    double threshold_snr = detect::DetectOptions{}.threshold_snr;
    double psf_sigma_px = 0.0;
    double gain_e_per_dn = 0.0;
    double frame_rate_hz = 0.0;
    double first_frame_s = 0.0;
    double saturation_dn = 65535.0;
    bool fit_sigma = false;
    int limb_exclusion_px = detect::DetectOptions{}.limb_exclusion_px;
    detect::TrackerOptions tracker;
  };
  auto a = std::make_shared<DetectArgs>();
  CLI::App* cmd = app.add_subcommand(
      "detect", "Find subpixel centroids in every frame, link them into tracks and find the burn-out");
  cmd->add_option("dataset", a->dataset, "dataset directory written by irtrack render");
  cmd->add_option("--frames", a->frames, "a plain directory of 16-bit <frame>.png/.fits instead");
  cmd->add_option("--out", a->out, "output directory for --frames (default: the frames directory)")
      ->check(NonEmpty());
  cmd->add_option("--camera-yaml", a->camera_yaml, "camera description YAML for --frames");
  cmd->add_option("--frame-rate-hz", a->frame_rate_hz, "frame rate for --frames without a YAML")
      ->default_str("")
      ->check(PositiveFinite());
  cmd->add_option("--first-frame-s", a->first_frame_s, "time of frame 0 for --frames [s]")->check(AnyFinite());
  cmd->add_option("--saturation-dn", a->saturation_dn, "saturation level for --frames [DN]")
      ->check(PositiveFinite());
  cmd->add_option("--psf-sigma-px", a->psf_sigma_px, "PSF sigma [px] (overrides the camera's)")
      ->default_str("")
      ->check(PositiveFinite());
  cmd->add_option("--gain-e-per-dn", a->gain_e_per_dn, "gain [e-/DN] (overrides the camera's)")
      ->default_str("")
      ->check(PositiveFinite());
  cmd->add_option("--threshold-snr", a->threshold_snr, "matched-filter detection threshold [sigma]")
      ->check(PositiveFinite());
  cmd->add_flag("--fit-sigma", a->fit_sigma, "fit the PSF sigma too");
  cmd->add_option("--limb-exclusion-px", a->limb_exclusion_px,
                  "no sources within this many px of the Earth's limb (cameras with a pose; 0: off)");
  cmd->add_option("--gate-chi2", a->tracker.gate_chi2, "tracker: association gate (chi-square, 2 dof)")
      ->check(PositiveFinite());
  cmd->add_option("--confirm-hits", a->tracker.confirm_hits, "tracker: detections needed to confirm a track (M)")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--confirm-window-frames", a->tracker.confirm_window_frames,
                  "tracker: ... within this many frames of the sequence (N >= M)")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--max-coast-s", a->tracker.max_coast_s,
                  "tracker: a confirmed track ends after a gap this long [s] (or --max-coast-frames frames)")
      ->check(NonNegativeFinite());
  cmd->add_option("--max-coast-frames", a->tracker.max_coast_frames,
                  "tracker: ... or this many frame intervals, when longer")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--format", a->format, "frames to read: auto, png, fits or hdf5 (<camera>/frames.h5)");
  cmd->add_option("--camera", a->cameras, "only these camera ids (default: all)")->default_str("");
  cmd->add_option("--threads", a->threads, "worker threads (0 = all cores)")->check(CLI::Range(0, kMaxThreads));
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->callback([a]() {
    detect::DetectRunOptions options;
    options.detect.threshold_snr = a->threshold_snr;
    options.detect.fit.fit_sigma = a->fit_sigma;
    options.detect.limb_exclusion_px = a->limb_exclusion_px;
    options.tracker = a->tracker;
    options.format = detect::ParseFrameFormat(a->format);
    options.threads = a->threads;
    options.quiet = a->quiet;
    options.psf_sigma_px = a->psf_sigma_px;
    options.gain_e_per_dn = a->gain_e_per_dn;
    options.cameras = a->cameras;
    if (!a->frames.empty()) {
      detect::CameraDescription camera;
      if (!a->camera_yaml.empty()) {
        camera = detect::LoadCameraYaml(a->camera_yaml);
      } else {
        if (!(a->frame_rate_hz > 0.0)) {
          throw ConfigError("--frames without --camera-yaml needs --frame-rate-hz > 0");
        }
        const auto files = detect::ListFrames(a->frames, options.format);
        const cv::Mat1w first = detect::ReadFrame(files.front()).image;
        camera.id = "camera";
        camera.width_px = first.cols;
        camera.height_px = first.rows;
        camera.frame_rate_hz = a->frame_rate_hz;
        camera.first_frame_s = a->first_frame_s;
        camera.saturation_dn = a->saturation_dn;
      }
      const std::string out = a->out.empty() ? a->frames : a->out;
      std::cout << detect::FormatSummary(
                       detect::DetectFrameDirectory(a->frames, camera, out, options))
                << "\nwrote " << out << "/{detections.csv,tracks.csv,burnout.yaml}\n";
      return;
    }
    if (a->dataset.empty()) throw ConfigError("detect: give DATASET_DIR or --frames DIR");
    for (const auto& s : detect::DetectDataset(a->dataset, options)) {
      std::cout << detect::FormatSummary(s) << "\n";
    }
  });

  struct ScoreArgs {
    std::string dataset;
    double gate_px = detect::ScoreOptions{}.match_gate_px;
    int limb_exclusion_px = detect::DetectOptions{}.limb_exclusion_px;
  };
  auto s = std::make_shared<ScoreArgs>();
  CLI::App* score = app.add_subcommand(
      "score", "Score detections, tracks and burn-out against the truth; writes detection_report.yaml");
  score->add_option("dataset", s->dataset, "dataset directory (after irtrack detect)")->required();
  score->add_option("--gate-px", s->gate_px, "match gate [px]");
  score->add_option("--limb-exclusion-px", s->limb_exclusion_px,
                    "the limb band irtrack detect excluded [px] (frames in it are counted apart)");
  score->callback([s]() {
    detect::ScoreOptions options;
    options.match_gate_px = s->gate_px;
    options.limb_exclusion_px = s->limb_exclusion_px;
    std::cout << detect::ScoreAndWriteReport(s->dataset, options);
    std::cout << "wrote " << s->dataset << "/detection_report.yaml\n";
  });
}

}  // namespace irtrack::apps
