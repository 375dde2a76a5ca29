// SPDX-License-Identifier: MIT
// irtrack campaign SCENARIO.yaml --runs N [--vary KEY=V1,V2,...]... --out DIR
//                  [--threads T] [--shard I/K] [--seed-base S]
// irtrack campaign-merge OUT SHARD_DIR...
// (apps/campaign.h; MPI: apps/campaign_mpi.h).
#include <iostream>
#include <memory>
#include <optional>
#include <opencv2/core.hpp>
#include <thread>

#include "apps/campaign.h"
#include "apps/campaign_mpi.h"
#include "apps/commands.h"
#include "core/error.h"
#include "core/threads.h"

namespace irtrack::apps {

namespace {

void ParseShard(const std::string& text, CampaignOptions* options) {
  const size_t slash = text.find('/');
  auto fail = [&]() {
    throw ConfigError("--shard '" + text + "': expected I/K with 0 <= I < K (0-based: --shard 0/4 ... 3/4)");
  };
  if (slash == std::string::npos) fail();
  try {
    size_t a = 0, b = 0;
    options->shard_index = std::stoll(text.substr(0, slash), &a);
    options->shard_count = std::stoll(text.substr(slash + 1), &b);
    if (a != slash || b != text.size() - slash - 1) fail();
  } catch (const std::logic_error&) {
    fail();
  }
  if (!(options->shard_count >= 1 && options->shard_index >= 0 && options->shard_index < options->shard_count)) fail();
}

}  // namespace

void AddCampaignCommands(CLI::App& app) {
  struct Args {
    std::string scenario;
    long long runs = 0;
    std::vector<std::string> vary;
    std::string out;
    int threads = 0;
    std::string shard;
    std::string seed_base;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "campaign",
      "Monte Carlo campaign / trade study: N seeded runs of the whole pipeline (both methods) for every "
      "combination of the varied keys; resumable, shardable, MPI-parallel");
  cmd->add_option("scenario", args->scenario, "scenario YAML file")->required();
  cmd->add_option("--runs", args->runs, "seeded runs per combination")
      ->required()
      ->default_str("")
      ->check(PositiveFinite());
  cmd->add_option("--vary", args->vary,
                  "KEY=V1,V2,...: a scenario key by its path (satellites[0].longitude_deg, "
                  "satellites[*].camera.frame_rate_hz, render.optics.psf_sigma_px, estimate.window) and its values; "
                  "repeat for a cartesian product")
      ->take_all()
      ->default_str("");
  cmd->add_option("--out", args->out,
                  "campaign directory: created, or resumed when it holds the same campaign")
      ->required()->check(NonEmpty());
  cmd->add_option("--threads", args->threads,
                  "jobs in parallel, each single-threaded (default: all hardware threads, shared by the MPI ranks "
                  "of a node)")
      ->check(CLI::Range(0, kMaxThreads));
  cmd->add_option("--shard", args->shard,
                  "I/K: run only the jobs with (combination * runs + run) % K == I (0-based); combine the shard "
                  "directories with irtrack campaign-merge");
  cmd->add_option("--seed-base", args->seed_base,
                  "seed base of the runs' seeds (default: the scenario's scenario.seed)");
  cmd->add_flag("--quiet", args->quiet, "no line per finished run");
  cmd->callback([args]() {
    CampaignOptions options;
    options.threads = args->threads;
    options.quiet = args->quiet;
    if (!args->shard.empty()) ParseShard(args->shard, &options);
    std::optional<std::uint64_t> seed_base;
    if (!args->seed_base.empty()) {
      size_t used = 0;
      try {
        seed_base = std::stoull(args->seed_base, &used);
      } catch (const std::logic_error&) {
        used = 0;
      }
      if (used != args->seed_base.size() || args->seed_base[0] == '-') {
        throw ConfigError("--seed-base '" + args->seed_base + "': expected a whole number >= 0");
      }
    }
    // Every rank checks the command line and the scenario by itself, before
    // MPI starts: a bad key stops every rank alike with exit code 2.
    const CampaignDefinition definition = MakeCampaignDefinition(args->scenario, args->runs, args->vary, seed_base);
    const int launcher_size = MpiLauncherSize();
    if (launcher_size > 1 && !BuiltWithMpi()) {
      throw ConfigError("started by an MPI launcher as one of " + std::to_string(launcher_size) +
                        " processes, but this irtrack was built without MPI: every process would run the whole "
                        "campaign (rebuild with libopenmpi-dev and -DIRTRACK_WITH_MPI=ON)");
    }
    std::unique_ptr<CampaignTransport> transport;
    if (launcher_size > 0 && BuiltWithMpi()) transport = StartMpi();
    if (options.threads == 0) {
      const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      options.threads = std::max(1, cores / (transport ? MpiLocalSize() : 1));
    }
    // A job is single-threaded; OpenCV's own pool would only oversubscribe.
    cv::setNumThreads(1);
    const bool root = !transport || transport->rank() == 0;
    const CampaignOutcome outcome = RunCampaign(definition, args->out, options, transport.get());
    if (!root) return;
    if (outcome.complete) {
      std::cout << "\n" << outcome.summary_table;
      std::cout << "wrote " << args->out << "/runs.csv, summary.csv, timing.csv\n";
    } else {
      std::cout << "shard " << options.shard_index << "/" << options.shard_count << " done: "
                << outcome.jobs_shard << " of " << outcome.jobs_total << " jobs in " << args->out
                << "/runs.csv; combine the shards with irtrack campaign-merge OUT DIR...\n";
    }
  });

  struct MergeArgs {
    std::string out;
    std::vector<std::string> shards;
    bool overwrite = false;
  };
  auto merge = std::make_shared<MergeArgs>();
  CLI::App* mcmd = app.add_subcommand(
      "campaign-merge",
      "Combine the directories of irtrack campaign --shard I/K into one campaign directory (the same runs.csv "
      "and summary.csv as one process)");
  mcmd->add_option("out", merge->out, "merged campaign directory (must not exist)")->required();
  mcmd->add_option("shards", merge->shards, "shard directories")->required()->default_str("");
  mcmd->add_flag("--overwrite", merge->overwrite, "replace an existing OUT");
  mcmd->callback([merge]() {
    std::vector<std::filesystem::path> shards(merge->shards.begin(), merge->shards.end());
    const CampaignOutcome outcome = MergeCampaigns(merge->out, shards, merge->overwrite);
    std::cout << outcome.summary_table;
    std::cout << "merged " << shards.size() << " shard(s), " << outcome.jobs_total << " jobs: wrote " << merge->out
              << "/runs.csv, summary.csv, timing.csv\n";
  });
}

}  // namespace irtrack::apps
