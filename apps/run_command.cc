// SPDX-License-Identifier: MIT
// irtrack run SCENARIO.yaml [--out DIR] [--save-frames] ...: the whole
// image-to-impact pipeline in one process (apps/pipeline.h).
#include <unistd.h>

#include <iostream>
#include <memory>
#include <optional>

#include "apps/commands.h"
#include "apps/pipeline.h"
#include "apps/scenario_file.h"
#include "core/error.h"
#include "core/threads.h"
#include "core/output_dir.h"

namespace irtrack::apps {

void AddRunCommand(CLI::App& app) {
  struct Args {
    std::string scenario;
    std::string out;
    bool save_frames = false;
    long long every = 1;
    int threads = 0;
    std::string window;
    bool quiet = false;
    bool overwrite = false;
    std::string method = "both";
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "run", "The whole pipeline in one process: simulate, render, detect, track, estimate, evaluate");
  cmd->add_option("scenario", args->scenario, "scenario YAML file")->required();
  cmd->add_option("--out", args->out, "write the run here (must not exist): truth, detections, tracks, estimates, reports")
      ->check(NonEmpty());
  cmd->add_flag("--save-frames", args->save_frames, "also keep the rendered frames (PNG16) under --out");
  cmd->add_option("--every", args->every, "with --save-frames: keep every N-th frame")
      ->check(PositiveFinite());
  cmd->add_option("--threads", args->threads, "render+detect workers (default: all cores)")
      ->check(CLI::Range(0, kMaxThreads));
  cmd->add_option("--window", args->window, "estimation window: ballistic, all, first:SECONDS or START:END");
  cmd->add_option("--method", args->method, "subpixel, paper or both")->check(CLI::IsMember({"subpixel", "paper", "both"}));
  cmd->add_flag("--quiet", args->quiet, "no progress bar");
  cmd->add_flag("--overwrite", args->overwrite, "replace an existing --out directory");
  cmd->callback([args]() {
    const ScenarioFile scenario = LoadScenarioFile(args->scenario);
    std::optional<StagingDir> staging;
    if (!args->out.empty()) staging.emplace(args->out, args->overwrite);
    else if (args->save_frames) throw ConfigError("--save-frames needs --out");
    PipelineOptions options;
    options.threads = args->threads;
    options.progress = !args->quiet && ::isatty(STDERR_FILENO);
    options.window = args->window;
    if (args->method != "both") options.methods = {args->method};
    if (args->save_frames) {
      options.save_frames_dir = staging->path();
      options.save_every = args->every;
    }
    const RunResult run = RunPipeline(scenario, options);
    const std::string summary = RunSummaryText(scenario, run);
    std::cout << summary;
    if (staging) {
      WriteRun(staging->path(), scenario, run, summary);
      staging->Commit();
      std::cout << "wrote " << args->out << "\n";
    }
    // A dark body leaves the ballistic fit nothing to fit: the run stands
    // on the boost fit then; it fails only when no impact estimate is usable.
    const bool boost_usable = run.boost && run.boost->IsUsable();
    for (const estimate::EstimationResult& r : run.results) {
      if (r.method == "subpixel" && !r.IsUsable() && !boost_usable) {
        throw RuntimeFailure("estimate failed: " + r.Failure() +
                             (run.boost ? "; boost fit: " + run.boost->Failure() : std::string()));
      }
    }
  });
}

}  // namespace irtrack::apps
