// SPDX-License-Identifier: MIT
// Monte Carlo campaigns and trade studies (`irtrack campaign`,
// `irtrack campaign-merge`).
//
// A campaign is a scenario file, N runs and zero or more varied keys
// (`--vary KEY=V1,V2,...`, KEY as in apps/yaml_path.h). Combinations are the
// cartesian product of the varied values, numbered from 0 with the first
// --vary key varying slowest. Each combination runs the same N seeds
// (common random numbers: the trade study compares combinations on the
// same noise): run r's scenario.seed is CampaignSeed(seed_base, r), the
// seed base being --seed-base or the file's own scenario.seed. A job is one
// (combination, run): one RunPipeline with every method on the same
// frames, so it gives one row per method. Jobs are numbered
// job = combination * runs + run; `--shard I/K` takes the jobs with
// job % K == I (0-based), and MPI ranks split a process's jobs again.
//
// The campaign directory DIR:
//   campaign.yaml      the definition (scenario hash, runs, seed base, vary,
//                      methods); a restart with another definition is refused
//   scenario.yaml      a copy of the scenario file
//   runs.partial.csv   every finished job's rows, appended (one write and an
//                      fsync per job) as jobs finish: what a restart skips
//   runs.csv           all rows, sorted by (combination, run, method in the
//                      definition's order of methods, e.g. subpixel, paper,
//                      boost): deterministic, byte for byte
//   timing.csv         combination,run,seed,method,run_time_s,estimate_time_s:
//                      the only figures that vary between executions, kept
//                      out of runs.csv so that it is byte-identical between a
//                      single process, merged shards and MPI
//   summary.csv        per (combination, method), when the campaign is complete
// runs.csv, timing.csv and summary.csv are written atomically at the end.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "apps/scenario_file.h"
#include "apps/yaml_path.h"

namespace irtrack::apps {

// One --vary KEY=V1,V2,...
struct VaryKey {
  YamlPath path;
  std::vector<std::string> values;
  const std::string& key() const { return path.text(); }
};

// Parses "KEY=V1,V2,..."; throws ConfigError on a missing '=', an empty
// value or a bad key path.
VaryKey ParseVaryArgument(const std::string& argument);

// Run r's seed: SplitMix64 of the seed base mixed with r, in [0, 2^62).
std::uint64_t CampaignSeed(std::uint64_t seed_base, long long run);

struct CampaignDefinition {
  std::string scenario_file;  // as given (informative; the content is what counts)
  std::string scenario_text;  // the file's content
  long long runs = 0;
  std::uint64_t seed_base = 0;
  std::vector<VaryKey> vary;
  // "boost" is the boost-phase fit (estimate/boost_run.h); the others are
  // the ballistic methods of RunPipeline. MakeCampaignDefinition (the CLI)
  // runs all three.
  std::vector<std::string> methods = {"subpixel", "paper"};

  long long NumCombinations() const;
  long long NumJobs() const { return NumCombinations() * runs; }
  // The value of each varied key in combination c.
  std::vector<std::string> CombinationValues(long long combination) const;
  // "KEY=V, KEY=V" (empty without --vary).
  std::string CombinationLabel(long long combination) const;
  std::string ScenarioHash() const;  // FNV-1a 64 of scenario_text, hex
  // The scenario of one job: the file with the combination's values and the
  // run's seed, parsed by ParseScenarioFile under a file name that says
  // what was varied ("smoke.yaml (vary render.optics.psf_sigma_px=1.0)").
  ScenarioFile JobScenario(long long combination, long long run) const;
  // campaign.yaml text and back.
  std::string Yaml() const;
  static CampaignDefinition FromYaml(const std::filesystem::path& campaign_yaml);
  // The first difference from `other` as "runs: 4 here, 2 there" (with the
  // two names given), or "" when they define the same campaign.
  std::string Difference(const CampaignDefinition& other, const std::string& here,
                         const std::string& there) const;
};

// Loads the scenario, parses --vary, checks every combination parses
// (ConfigError naming the key or the file and line otherwise).
CampaignDefinition MakeCampaignDefinition(const std::string& scenario_file, long long runs,
                                          const std::vector<std::string>& vary_arguments,
                                          const std::optional<std::uint64_t>& seed_base);

// Columns of runs.csv, and of runs.partial.csv (runs.csv's plus
// run_time_s and estimate_time_s).
std::vector<std::string> RunsColumns(const CampaignDefinition& definition);
std::vector<std::string> PartialColumns(const CampaignDefinition& definition);

// Runs one job (never throws: a failure becomes rows with converged = 0 and
// the reason) and returns its lines of runs.partial.csv, one per method,
// each ending in '\n'.
std::string RunCampaignJob(const CampaignDefinition& definition, long long job);

// Finished jobs: job index -> its partial lines (one per method, in method order).
using JobLines = std::map<long long, std::vector<std::string>>;

// Parses runs.partial.csv text: complete lines of complete jobs only (a
// torn last line or a job missing a method, from a killed process, is left
// out to be run again). Throws InputError if the header is not the
// campaign's or a row contradicts it (a seed that is not the run's).
JobLines ParsePartialRows(const CampaignDefinition& definition, const std::string& text,
                          const std::string& name);

// runs.csv / timing.csv text of the finished jobs, sorted by job.
// runs.partial.csv's text of these jobs (its header, then each job's lines).
std::string PartialText(const CampaignDefinition& definition, const JobLines& jobs);
std::string RunsCsv(const CampaignDefinition& definition, const JobLines& jobs);
std::string TimingCsv(const CampaignDefinition& definition, const JobLines& jobs);

// Summary statistics.
// Linear interpolation between order statistics (numpy's default, R type 7);
// NaN for an empty sample.
double Quantile(std::vector<double> values, double probability);
// The 95 % interval of the mean NEES of n independent runs with `dof`
// degrees of freedom: [chi2_{dof n}(0.025) / n, chi2_{dof n}(0.975) / n].
struct NeesInterval {
  double lo = 0.0;
  double hi = 0.0;
};
NeesInterval MeanNeesInterval(long long n, int dof = 6);

struct SummaryRow {
  long long combination = 0;
  std::string method;
  std::vector<std::string> values;
  long long runs = 0;
  long long failures = 0;
  double median_impact_error_km = 0.0, p90_impact_error_km = 0.0;
  double mean_nees = 0.0;
  NeesInterval nees_interval;
  bool nees_consistent = false;
  double coverage_90 = 0.0;
  double median_cep50_km = 0.0, median_crlb_cep50_km = 0.0, median_ratio_to_crlb = 0.0;
  // Position at the epoch: the RMS of the error norm over the converged
  // runs and the median bound on it (runs.csv crlb_position_sigma_m).
  double rms_position_error_m = 0.0, median_crlb_position_sigma_m = 0.0;
  // Median of crlb_with_pose_cep50_km (NaN when no run has pose knowledge
  // errors) and the median error over it.
  double median_crlb_with_pose_cep50_km = 0.0, median_ratio_to_crlb_with_pose = 0.0;
};
// From runs.csv text (statistics over the converged rows of each
// combination and method; NaN where there are none).
std::vector<SummaryRow> Summarize(const CampaignDefinition& definition, const std::string& runs_csv);
std::string SummaryCsv(const CampaignDefinition& definition, const std::vector<SummaryRow>& rows);
std::string SummaryTable(const CampaignDefinition& definition, const std::vector<SummaryRow>& rows);

// How a process takes part in a campaign.
struct CampaignOptions {
  int threads = 0;          // parallel jobs; 0: hardware threads
  long long shard_index = 0;
  long long shard_count = 1;
  bool quiet = false;       // no line per finished job
};

// Moves job results between MPI ranks (apps/campaign_mpi.h); the single
// process uses none.
class CampaignTransport {
 public:
  virtual ~CampaignTransport() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Rank 0's text to every rank.
  virtual void Broadcast(std::string* text) = 0;
  // Not rank 0: one finished job's lines to rank 0; Finish() after the last.
  virtual void Send(const std::string& lines) = 0;
  virtual void Finish() = 0;
  // Rank 0: a received job's lines, or false if none is waiting; sets
  // *finished_rank when a rank said Finish() instead.
  virtual bool Poll(std::string* lines, int* finished_rank) = 0;
  // Ends every rank (after an error on one of them).
  [[noreturn]] virtual void Abort(int exit_code) = 0;
};

struct CampaignOutcome {
  long long jobs_total = 0;     // of the campaign
  long long jobs_shard = 0;     // of this shard
  long long jobs_skipped = 0;   // already in runs.partial.csv
  long long jobs_run = 0;       // by this process (all ranks, on rank 0)
  bool complete = false;        // every job of the campaign is in DIR
  std::string summary_table;    // when complete
};

// Runs (or resumes) the campaign in `dir`. Throws ConfigError when `dir`
// holds another campaign (naming the difference) or is not a campaign
// directory. `transport` null: one process.
CampaignOutcome RunCampaign(const CampaignDefinition& definition, const std::filesystem::path& dir,
                            const CampaignOptions& options, CampaignTransport* transport = nullptr);

// Combines shard directories into `out` (StagingDir: must not exist unless
// overwrite): the same files as a single-process campaign. Throws
// InputError if the shards are of different campaigns (naming the
// difference) or together lack jobs (naming the first missing ones).
CampaignOutcome MergeCampaigns(const std::filesystem::path& out, const std::vector<std::filesystem::path>& shards,
                               bool overwrite);

}  // namespace irtrack::apps
