// SPDX-License-Identifier: MIT
#include "apps/campaign.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <limits>
#include <iostream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "apps/pipeline.h"
#include "core/config_reader.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/strings.h"
#include "core/threads.h"
#include "core/output_dir.h"
#include "detect/scoring.h"
#include "estimate/impact.h"
#include "render/counter_rng.h"
#include "sim/scenario.h"

namespace irtrack::apps {

namespace fs = std::filesystem;

namespace {

// 2: runs.csv appends truth_cd_scale; 3: and crlb_with_pose_cep50_km;
// 4: a "boost" method row per run and the boost_* columns on every row.
constexpr int kCampaignVersion = 4;

constexpr std::uint64_t kSeedMask = (std::uint64_t{1} << 62) - 1;  // scenario.seed's range

std::string VaryText(const std::vector<VaryKey>& vary) {
  if (vary.empty()) return "(none)";
  std::vector<std::string> parts;
  for (const VaryKey& v : vary) parts.push_back(v.key() + "=" + Join(v.values, ","));
  return Join(parts, " ");
}

// The "KEY: A there, B here" text of the first difference, or "".
std::string CompareField(const std::string& what, const std::string& a, const std::string& b,
                         const std::string& here, const std::string& there) {
  if (a == b) return "";
  return what + " is " + a + " in " + here + " but " + b + " in " + there;
}

int FieldIndex(const std::vector<std::string>& columns, const std::string& name) {
  const auto it = std::find(columns.begin(), columns.end(), name);
  IRTRACK_CHECK(it != columns.end()) << "no column " << name;
  return static_cast<int>(it - columns.begin());
}

}  // namespace

VaryKey ParseVaryArgument(const std::string& argument) {
  const size_t eq = argument.find('=');
  if (eq == std::string::npos) {
    throw ConfigError("--vary '" + argument + "': expected KEY=V1,V2,... (e.g. render.optics.psf_sigma_px=0.5,1.0)");
  }
  VaryKey vary{YamlPath::Parse(Trim(argument.substr(0, eq))), {}};
  for (const std::string& v : Split(argument.substr(eq + 1), ',')) {
    const std::string value = Trim(v);
    if (value.empty()) throw ConfigError("--vary " + vary.key() + ": empty value in '" + argument + "'");
    if (std::find(vary.values.begin(), vary.values.end(), value) != vary.values.end()) {
      throw ConfigError("--vary " + vary.key() + ": value '" + value + "' given twice");
    }
    vary.values.push_back(value);
  }
  return vary;
}

std::uint64_t CampaignSeed(std::uint64_t seed_base, long long run) {
  return Mix64(Mix64(seed_base) ^ static_cast<std::uint64_t>(run)) & kSeedMask;
}

long long CampaignDefinition::NumCombinations() const {
  long long n = 1;
  for (const VaryKey& v : vary) n *= static_cast<long long>(v.values.size());
  return n;
}

std::vector<std::string> CampaignDefinition::CombinationValues(long long combination) const {
  std::vector<std::string> values(vary.size());
  // The first key varies slowest: the last is the innermost digit.
  for (size_t i = vary.size(); i-- > 0;) {
    const long long n = static_cast<long long>(vary[i].values.size());
    values[i] = vary[i].values[static_cast<size_t>(combination % n)];
    combination /= n;
  }
  return values;
}

std::string CampaignDefinition::CombinationLabel(long long combination) const {
  const std::vector<std::string> values = CombinationValues(combination);
  std::vector<std::string> parts;
  for (size_t i = 0; i < vary.size(); ++i) parts.push_back(vary[i].key() + "=" + values[i]);
  return Join(parts, ", ");
}

std::string CampaignDefinition::ScenarioHash() const {
  char buffer[24];
  std::snprintf(buffer, sizeof(buffer), "%016llx",
                static_cast<unsigned long long>(render::HashId(scenario_text)));
  return buffer;
}

ScenarioFile CampaignDefinition::JobScenario(long long combination, long long run) const {
  const std::string label = CombinationLabel(combination);
  const std::string file = label.empty() ? scenario_file : scenario_file + " (vary " + label + ")";
  const ConfigReader parsed = ConfigReader::FromString(scenario_text, scenario_file);
  YAML::Node root = parsed.node();
  const std::vector<std::string> values = CombinationValues(combination);
  for (size_t i = 0; i < vary.size(); ++i) SetYamlScalar(root, vary[i].path, values[i], scenario_file);
  SetYamlScalar(root, YamlPath::Parse("scenario.seed"), std::to_string(CampaignSeed(seed_base, run)),
                scenario_file);
  return ParseScenarioFile(ConfigReader(root, "", file));
}

std::string CampaignDefinition::Yaml() const {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "campaign_version" << YAML::Value << kCampaignVersion;
  out << YAML::Key << "scenario_file" << YAML::Value << scenario_file;
  out << YAML::Key << "scenario_fnv1a64" << YAML::Value << ScenarioHash();
  out << YAML::Key << "runs" << YAML::Value << runs;
  out << YAML::Key << "seed_base" << YAML::Value << std::to_string(seed_base);
  out << YAML::Key << "methods" << YAML::Value << YAML::Flow << methods;
  out << YAML::Key << "vary" << YAML::Value << YAML::BeginSeq;
  for (const VaryKey& v : vary) {
    out << YAML::BeginMap << YAML::Key << "key" << YAML::Value << v.key() << YAML::Key << "values"
        << YAML::Value << YAML::Flow << v.values << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string("# irtrack campaign definition: a restart with another one is refused.\n") + out.c_str() +
         "\n";
}

CampaignDefinition CampaignDefinition::FromYaml(const fs::path& campaign_yaml) {
  const ConfigReader r = ConfigReader::FromFile(campaign_yaml.string());
  CampaignDefinition d;
  if (r.Integer("campaign_version", 1, 1000) != kCampaignVersion) {
    r.Fail("campaign_version", "is not " + std::to_string(kCampaignVersion) + " (another irtrack version)");
  }
  d.scenario_file = r.String("scenario_file");
  const std::string hash = r.String("scenario_fnv1a64");
  d.runs = r.Integer("runs", 1, 1LL << 40);
  d.seed_base = std::stoull(r.String("seed_base"));
  d.methods.clear();
  for (const YAML::Node& m : r.node()["methods"]) d.methods.push_back(m.as<std::string>());
  for (const YAML::Node& v : r.node()["vary"]) {
    VaryKey key{YamlPath::Parse(v["key"].as<std::string>()), {}};
    for (const YAML::Node& value : v["values"]) key.values.push_back(value.as<std::string>());
    d.vary.push_back(std::move(key));
  }
  d.scenario_text = ReadFile(campaign_yaml.parent_path() / "scenario.yaml");
  if (d.ScenarioHash() != hash) {
    throw InputError((campaign_yaml.parent_path() / "scenario.yaml").string() +
                     ": does not match the hash in campaign.yaml (edited after the campaign started?)");
  }
  return d;
}

std::string CampaignDefinition::Difference(const CampaignDefinition& other, const std::string& here,
                                           const std::string& there) const {
  std::string d = CompareField("the scenario content (FNV-1a " + ScenarioHash() + " vs " + other.ScenarioHash() + ")",
                               ScenarioHash(), other.ScenarioHash(), here, there);
  if (!d.empty()) return "the scenario file's content differs (" + scenario_file + " in " + here + ", " +
                         other.scenario_file + " in " + there + ")";
  if (!(d = CompareField("--runs", std::to_string(runs), std::to_string(other.runs), here, there)).empty()) return d;
  if (!(d = CompareField("--seed-base", std::to_string(seed_base), std::to_string(other.seed_base), here, there))
           .empty()) {
    return d;
  }
  if (!(d = CompareField("--vary", VaryText(vary), VaryText(other.vary), here, there)).empty()) return d;
  return CompareField("the methods", Join(methods, ","), Join(other.methods, ","), here, there);
}

CampaignDefinition MakeCampaignDefinition(const std::string& scenario_file, long long runs,
                                          const std::vector<std::string>& vary_arguments,
                                          const std::optional<std::uint64_t>& seed_base) {
  if (runs < 1) throw ConfigError("--runs must be at least 1, got " + std::to_string(runs));
  CampaignDefinition d;
  d.scenario_file = scenario_file;
  std::error_code ec;
  if (!fs::is_regular_file(scenario_file, ec)) throw ConfigError(scenario_file + ": cannot open: no such file");
  d.scenario_text = ReadFile(scenario_file);
  d.runs = runs;
  std::set<std::string> keys;
  for (const std::string& argument : vary_arguments) {
    VaryKey v = ParseVaryArgument(argument);
    if (v.key() == "scenario.seed") {
      throw ConfigError("--vary scenario.seed: the campaign sets each run's seed (use --runs and --seed-base)");
    }
    if (!keys.insert(v.key()).second) throw ConfigError("--vary " + v.key() + ": the key is varied twice");
    d.vary.push_back(std::move(v));
  }
  const ScenarioFile base = ParseScenarioFile(ConfigReader::FromString(d.scenario_text, scenario_file));
  d.seed_base = seed_base ? *seed_base : base.sim.seed;
  // Every combination must parse before anything runs or is written.
  for (long long c = 0; c < d.NumCombinations(); ++c) {
    const ScenarioFile s = d.JobScenario(c, 0);
    if (!s.render) throw ConfigError(scenario_file + ": render: is required but missing (a campaign renders frames)");
  }
  d.methods = {"subpixel", "paper", "boost"};
  return d;
}

namespace {

// The directory of a campaign: checks or creates its definition, loads the
// finished jobs and appends new ones durably.
class CampaignDir {
 public:
  CampaignDir(const fs::path& dir, const CampaignDefinition& definition) : dir_(dir), definition_(definition) {
    std::error_code ec;
    const fs::path yaml = dir / "campaign.yaml";
    if (fs::exists(dir, ec)) {
      if (!fs::is_directory(dir, ec)) throw ConfigError(dir.string() + ": exists and is not a directory");
      if (fs::exists(yaml, ec)) {
        const CampaignDefinition existing = CampaignDefinition::FromYaml(yaml);
        const std::string difference = existing.Difference(definition, yaml.string(), "this command line");
        if (!difference.empty()) {
          throw ConfigError(dir.string() + ": holds another campaign: " + difference +
                            " (resume with the same command line, or use another --out)");
        }
      } else if (!fs::is_empty(dir, ec)) {
        throw ConfigError(dir.string() + ": exists and is not a campaign directory (no campaign.yaml)");
      }
    }
    fs::create_directories(dir, ec);
    if (ec) throw InputError(dir.string() + ": cannot create: " + ec.message());
    if (!fs::exists(yaml, ec)) {
      WriteFileAtomically(dir / "scenario.yaml", definition.scenario_text);
      WriteFileAtomically(yaml, definition.Yaml());
    }
    const fs::path partial = dir / "runs.partial.csv";
    std::string text;
    if (fs::exists(partial, ec)) {
      text = ReadFile(partial);
      jobs_ = ParsePartialRows(definition, text, partial.string());
    }
    // Leave exactly the complete jobs (a torn tail from a kill is dropped)
    // so that appends start on a clean line.
    const std::string clean = PartialText(definition, jobs_);
    if (clean != text) WriteFileAtomically(partial, clean);
    fd_ = ::open(partial.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (fd_ < 0) throw InputError(partial.string() + ": cannot open for appending");
  }
  ~CampaignDir() {
    if (fd_ >= 0) ::close(fd_);
  }
  CampaignDir(const CampaignDir&) = delete;
  CampaignDir& operator=(const CampaignDir&) = delete;

  const JobLines& jobs() const { return jobs_; }

  // One job's lines: one write, then fsync, so a kill loses at most the
  // job in flight (and a torn line is dropped on restart).
  long long Append(const std::string& lines) {
    const std::vector<std::string> f = Split(lines.substr(0, lines.find(',', lines.find(',') + 1)), ',');
    const long long job = std::stoll(f.at(0)) * definition_.runs + std::stoll(f.at(1));
    size_t done = 0;
    while (done < lines.size()) {
      const ssize_t n = ::write(fd_, lines.data() + done, lines.size() - done);
      if (n < 0) throw InputError((dir_ / "runs.partial.csv").string() + ": write failed");
      done += static_cast<size_t>(n);
    }
    if (::fsync(fd_) != 0) throw InputError((dir_ / "runs.partial.csv").string() + ": fsync failed");
    std::vector<std::string> rows;
    for (const std::string& l : Split(lines, '\n')) {
      if (!l.empty()) rows.push_back(l + "\n");
    }
    jobs_[job] = rows;
    return job;
  }

 private:
  fs::path dir_;
  const CampaignDefinition& definition_;
  JobLines jobs_;
  int fd_ = -1;
};

// Writes runs.csv and timing.csv, and summary.csv when complete.
CampaignOutcome WriteOutputs(const fs::path& dir, const CampaignDefinition& definition, const JobLines& jobs,
                             CampaignOutcome outcome) {
  const std::string runs = RunsCsv(definition, jobs);
  WriteFileAtomically(dir / "runs.csv", runs);
  WriteFileAtomically(dir / "timing.csv", TimingCsv(definition, jobs));
  outcome.complete = static_cast<long long>(jobs.size()) == definition.NumJobs();
  if (outcome.complete) {
    const std::vector<SummaryRow> rows = Summarize(definition, runs);
    WriteFileAtomically(dir / "summary.csv", SummaryCsv(definition, rows));
    outcome.summary_table = SummaryTable(definition, rows);
  }
  return outcome;
}

// A one-line account of a finished job.
std::string JobLine(const CampaignDefinition& definition, const std::string& lines, long long done,
                    long long total) {
  const std::vector<std::string> columns = PartialColumns(definition);
  const int c_conv = FieldIndex(columns, "converged"), c_fail = FieldIndex(columns, "failure"),
            c_err = FieldIndex(columns, "impact_error_km"), c_time = FieldIndex(columns, "run_time_s");
  std::ostringstream out;
  std::string time;
  for (const std::string& l : Split(lines, '\n')) {
    if (l.empty()) continue;
    const std::vector<std::string> f = Split(l, ',');
    if (out.tellp() == 0) {
      const long long c = std::stoll(f[0]);
      const std::string label = definition.CombinationLabel(c);
      out << "campaign: " << done << "/" << total << " combination " << c << (label.empty() ? "" : " (" + label + ")")
          << " run " << f[1] << ":";
    }
    out << " " << f[3] << " "
        << (f[static_cast<size_t>(c_conv)] == "1" ? f[static_cast<size_t>(c_err)] + " km"
                                                  : "FAILED (" + f[static_cast<size_t>(c_fail)] + ")");
    time = f[static_cast<size_t>(c_time)];
  }
  out << ", " << time << " s";
  return out.str();
}

}  // namespace

CampaignOutcome RunCampaign(const CampaignDefinition& definition, const fs::path& dir, const CampaignOptions& options,
                            CampaignTransport* transport) {
  if (!(options.shard_count >= 1 && options.shard_index >= 0 && options.shard_index < options.shard_count)) {
    throw ConfigError("--shard " + std::to_string(options.shard_index) + "/" + std::to_string(options.shard_count) +
                      ": expected I/K with 0 <= I < K");
  }
  const int rank = transport ? transport->rank() : 0;
  const int ranks = transport ? transport->size() : 1;
  CampaignOutcome outcome;
  outcome.jobs_total = definition.NumJobs();
  std::optional<CampaignDir> campaign_dir;
  // Rank 0 owns the directory and tells the others what is left to do (or
  // the error that stops everyone).
  std::string plan;
  if (rank == 0) {
    try {
      campaign_dir.emplace(dir, definition);
      std::ostringstream todo;
      todo << "ok";
      for (long long job = options.shard_index; job < definition.NumJobs(); job += options.shard_count) {
        ++outcome.jobs_shard;
        if (campaign_dir->jobs().count(job)) {
          ++outcome.jobs_skipped;
        } else {
          todo << " " << job;
        }
      }
      plan = todo.str();
    } catch (const ConfigError& e) {
      plan = std::string("config ") + e.what();
    } catch (const std::exception& e) {
      plan = std::string("input ") + e.what();
    }
  }
  if (transport) transport->Broadcast(&plan);
  if (plan.rfind("config ", 0) == 0) throw ConfigError(plan.substr(7));
  if (plan.rfind("input ", 0) == 0) throw InputError(plan.substr(6));
  std::vector<long long> todo;
  {
    std::istringstream in(plan.substr(2));
    long long job = 0;
    while (in >> job) todo.push_back(job);
  }
  std::vector<long long> mine;
  for (size_t i = 0; i < todo.size(); ++i) {
    if (static_cast<int>(i % static_cast<size_t>(ranks)) == rank) mine.push_back(todo[i]);
  }
  if (rank == 0 && !options.quiet) {
    std::cout << "campaign: " << definition.NumCombinations() << " combination(s) x " << definition.runs
              << " run(s) = " << definition.NumJobs() << " jobs";
    if (options.shard_count > 1) {
      std::cout << "; shard " << options.shard_index << "/" << options.shard_count << ": " << outcome.jobs_shard;
    }
    std::cout << "; " << outcome.jobs_skipped << " already done, " << todo.size() << " to run";
    if (ranks > 1) std::cout << " on " << ranks << " MPI ranks";
    std::cout << std::endl;
  }

  // Local workers; the calling thread alone writes the file and talks MPI.
  const int threads =
      std::min<int>(static_cast<int>(std::max<size_t>(mine.size(), 1)), ResolveThreads(options.threads));
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<std::string> results;
  std::atomic<size_t> next{0};
  size_t finished_local = 0;
  std::string worker_error;  // a bug: RunCampaignJob turns failures into rows
  std::vector<std::thread> pool;
  auto worker = [&]() {
    while (true) {
      const size_t i = next.fetch_add(1);
      if (i >= mine.size()) break;
      try {
        std::string lines = RunCampaignJob(definition, mine[i]);
        std::lock_guard<std::mutex> lock(mutex);
        results.push_back(std::move(lines));
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        if (worker_error.empty()) worker_error = "job " + std::to_string(mine[i]) + ": " + e.what();
        next = mine.size();
      }
      ready.notify_one();
    }
  };
  if (!mine.empty()) StartThreads(threads, worker, [&] { next = mine.size(); }, &pool);
  long long recorded = outcome.jobs_skipped;
  int ranks_finished = 1;  // rank 0 itself, once its own jobs are done (checked below)
  auto record = [&](const std::string& lines) {
    campaign_dir->Append(lines);
    ++outcome.jobs_run;
    ++recorded;
    if (!options.quiet) std::cout << JobLine(definition, lines, recorded, outcome.jobs_shard) << std::endl;
  };
  try {
    while (true) {
      std::deque<std::string> batch;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ready.wait_for(lock, std::chrono::milliseconds(transport ? 20 : 500),
                       [&]() { return !results.empty() || !worker_error.empty(); });
        if (!worker_error.empty()) throw std::logic_error(worker_error);
        batch.swap(results);
      }
      for (const std::string& lines : batch) {
        ++finished_local;
        if (rank == 0) {
          record(lines);
        } else {
          transport->Send(lines);
        }
      }
      if (rank == 0 && transport) {
        std::string lines;
        int finished_rank = -1;
        while (transport->Poll(&lines, &finished_rank)) {
          if (finished_rank >= 0) {
            ++ranks_finished;
            finished_rank = -1;
          } else {
            record(lines);
          }
        }
      }
      if (finished_local == mine.size() && (rank != 0 || ranks_finished == ranks)) break;
    }
  } catch (const std::exception& e) {
    next = mine.size();
    for (std::thread& t : pool) t.join();
    if (transport && transport->size() > 1) {
      // The other ranks would wait for this one forever: stop them all.
      std::cerr << "irtrack: error: MPI rank " << rank << ": " << e.what() << std::endl;
      transport->Abort(1);
    }
    throw;
  }
  for (std::thread& t : pool) t.join();
  if (rank != 0) {
    transport->Finish();
    return outcome;
  }
  return WriteOutputs(dir, definition, campaign_dir->jobs(), outcome);
}

CampaignOutcome MergeCampaigns(const fs::path& out, const std::vector<fs::path>& shards, bool overwrite) {
  if (shards.empty()) throw ConfigError("campaign-merge: no shard directories given");
  std::optional<CampaignDefinition> definition;
  JobLines jobs;
  for (const fs::path& shard : shards) {
    const fs::path yaml = shard / "campaign.yaml";
    std::error_code ec;
    if (!fs::is_regular_file(yaml, ec)) throw InputError(shard.string() + ": not a campaign directory (no campaign.yaml)");
    const CampaignDefinition d = CampaignDefinition::FromYaml(yaml);
    if (!definition) {
      definition = d;
    } else {
      const std::string difference = definition->Difference(d, shards[0].string(), shard.string());
      if (!difference.empty()) throw InputError("campaign-merge: not the same campaign: " + difference);
    }
    const fs::path partial = shard / "runs.partial.csv";
    if (!fs::is_regular_file(partial, ec)) continue;  // a shard that has run nothing yet
    for (auto& [job, lines] : ParsePartialRows(*definition, ReadFile(partial), partial.string())) {
      const auto it = jobs.find(job);
      if (it == jobs.end()) {
        jobs[job] = lines;
      } else if (RunsCsv(*definition, {{job, it->second}}) != RunsCsv(*definition, {{job, lines}})) {
        throw InputError("campaign-merge: job " + std::to_string(job) + " has different rows in two shards (" +
                         partial.string() + ")");
      }
    }
  }
  std::vector<long long> missing;
  for (long long job = 0; job < definition->NumJobs(); ++job) {
    if (!jobs.count(job)) missing.push_back(job);
  }
  if (!missing.empty()) {
    std::ostringstream what;
    what << "campaign-merge: the shards lack " << missing.size() << " of " << definition->NumJobs()
         << " jobs (job = combination * runs + run; shard I of K runs job % K == I): ";
    for (size_t i = 0; i < missing.size() && i < 5; ++i) {
      what << (i ? ", " : "") << "job " << missing[i] << " (combination " << missing[i] / definition->runs
           << " run " << missing[i] % definition->runs << ")";
    }
    if (missing.size() > 5) what << ", ...";
    throw InputError(what.str());
  }
  StagingDir staging(out, overwrite);
  WriteFileAtomically(staging.path() / "scenario.yaml", definition->scenario_text);
  WriteFileAtomically(staging.path() / "campaign.yaml", definition->Yaml());
  WriteFileAtomically(staging.path() / "runs.partial.csv", PartialText(*definition, jobs));
  CampaignOutcome outcome;
  outcome.jobs_total = outcome.jobs_shard = outcome.jobs_skipped = definition->NumJobs();
  outcome = WriteOutputs(staging.path(), *definition, jobs, outcome);
  staging.Commit();
  return outcome;
}

}  // namespace irtrack::apps
