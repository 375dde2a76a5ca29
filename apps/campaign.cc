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
#include "core/threads.h"
#include "core/output_dir.h"
#include "detect/scoring.h"
#include "estimate/impact.h"
#include "render/counter_rng.h"
#include "sim/scenario.h"

namespace irtrack::apps {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// 2: runs.csv appends truth_cd_scale; 3: and crlb_with_pose_cep50_km;
// 4: a "boost" method row per run and the boost_* columns on every row.
constexpr int kCampaignVersion = 4;

// The boost fit's figures, on every row of a run (estimate/evaluation/report.h).
const std::vector<std::string>& BoostColumns() {
  static const std::vector<std::string> columns = {
      "boost_converged",          "boost_launch_point_error_m",  "boost_launch_time_error_s",
      "boost_burnout_position_error_m", "boost_burnout_velocity_error_mps", "boost_burnout_time_error_s",
      "boost_impact_error_km",    "boost_cep50_km",              "boost_crlb_cep50_km",
      "boost_nees",               "boost_truth_in_90_ellipse"};
  return columns;
}
constexpr std::uint64_t kSeedMask = (std::uint64_t{1} << 62) - 1;  // scenario.seed's range

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> Split(const std::string& s, char separator) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t p = s.find(separator, start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

// A number as runs.csv writes it: 10 significant digits (round trips the
// figures to far below their meaning), empty when not finite.
std::string Num(double x, int digits = 10) {
  if (std::isinf(x) && x > 0.0) return "inf";  // a quantile that failed runs reach
  if (!std::isfinite(x)) return "";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*g", digits, x);
  return buffer;
}

// CSV has no quoting here: a failure reason loses its commas and newlines.
std::string CsvSafe(std::string s) {
  for (char& c : s) {
    if (c == ',') c = ';';
    if (c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

std::string Join(const std::vector<std::string>& parts, const std::string& separator) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) out += (i ? separator : "") + parts[i];
  return out;
}

std::string VaryText(const std::vector<VaryKey>& vary) {
  if (vary.empty()) return "(none)";
  std::vector<std::string> parts;
  for (const VaryKey& v : vary) parts.push_back(v.key() + "=" + Join(v.values, ","));
  return Join(parts, " ");
}

// Per-axis RMS of the fitted observations against the true apparent image
// position at their frame (sim::ApparentTrackPoint, the renderer's and the
// estimator's line of sight), over those within the scoring match gate
// (detect::ScoreOptions: the same gate `irtrack score` matches with). For
// the subpixel method these are the detector's centroids of the target
// track in the window; for the paper method its smoothed integer pixels.
double CentroidRms(const ScenarioFile& scenario, const RunResult& run, const estimate::EstimationResult& r) {
  const double gate_px = detect::ScoreOptions{}.match_gate_px;
  double sum2 = 0.0;
  long long n = 0;
  for (const estimate::Observation& o : r.estimate.observations) {
    if (o.camera_index < 0 || static_cast<size_t>(o.camera_index) >= run.cameras.size()) continue;
    const sim::SatelliteCamera& camera = run.cameras[static_cast<size_t>(o.camera_index)];
    const long long k = std::llround((o.t_s - camera.first_frame_s) * camera.frame_rate_hz);
    if (std::abs(camera.FrameTime(k) - o.t_s) > 1e-6) continue;
    const sim::TrackPoint truth = sim::ApparentTrackPoint(camera, run.truth, k, scenario.sim.line_of_sight,
                                                          scenario.sim.earth_margin_m);
    if (!truth.in_front) continue;
    const Eigen::Vector2d e = o.pixel - truth.pixel;
    if (!(e.norm() <= gate_px)) continue;
    sum2 += e.squaredNorm();
    ++n;
  }
  return n > 0 ? std::sqrt(0.5 * sum2 / static_cast<double>(n)) : std::nan("");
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

std::vector<std::string> RunsColumns(const CampaignDefinition& definition) {
  std::vector<std::string> c = {"combination", "run", "seed", "method"};
  for (const VaryKey& v : definition.vary) c.push_back(v.key());
  for (const char* name :
       {"converged", "failure", "impact_error_km", "cep50_km", "cep90_km", "crlb_cep50_km", "inside_90", "nees",
        "position_error_m", "velocity_error_mps", "pos_err_x_m", "pos_err_y_m", "pos_err_z_m", "vel_err_x_mps",
        "vel_err_y_mps", "vel_err_z_mps", "rms_residual_px", "centroid_rms_px", "burnout_error_s",
        "num_observations", "crlb_correlated_cep50_km", "crlb_position_sigma_m", "truth_cd_scale",
        "crlb_with_pose_cep50_km"}) {
    c.push_back(name);
  }
  for (const std::string& name : BoostColumns()) c.push_back(name);
  return c;
}

std::vector<std::string> PartialColumns(const CampaignDefinition& definition) {
  std::vector<std::string> c = RunsColumns(definition);
  c.push_back("run_time_s");
  c.push_back("estimate_time_s");
  return c;
}

std::string RunCampaignJob(const CampaignDefinition& definition, long long job) {
  const long long combination = job / definition.runs;
  const long long run_index = job % definition.runs;
  const std::uint64_t seed = CampaignSeed(definition.seed_base, run_index);
  const std::vector<std::string> values = definition.CombinationValues(combination);
  const auto t0 = Clock::now();
  std::string failure;
  RunResult run;
  std::optional<ScenarioFile> scenario;
  try {
    scenario = definition.JobScenario(combination, run_index);
    PipelineOptions options;
    options.threads = 1;  // one job per core: jobs scale, frames within a job need not
    options.progress = false;
    options.methods.clear();
    for (const std::string& m : definition.methods) {
      if (m != "boost") options.methods.push_back(m);
    }
    options.boost = std::find(definition.methods.begin(), definition.methods.end(), "boost") !=
                    definition.methods.end();
    run = RunPipeline(*scenario, options);
  } catch (const std::exception& e) {
    failure = e.what();
    if (failure.empty()) failure = "exception";
  }
  const double run_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::string lines;
  for (size_t m = 0; m < definition.methods.size(); ++m) {
    const std::string& method = definition.methods[m];
    std::vector<std::string> f = {std::to_string(combination), std::to_string(run_index), std::to_string(seed),
                                  method};
    f.insert(f.end(), values.begin(), values.end());
    const estimate::Report* report = nullptr;
    const estimate::EstimationResult* result = nullptr;
    if (failure.empty()) {
      for (size_t i = 0; i < run.reports.size(); ++i) {
        if (run.reports[i].method == method) {
          report = &run.reports[i];
          result = &run.results[i];
        }
      }
      if (method == "boost" && run.boost_report) report = &*run.boost_report;
    }
    std::string row_failure = failure;
    if (row_failure.empty() && report == nullptr) row_failure = "no result for method " + method;
    if (row_failure.empty() && !report->usable) {
      row_failure = report->failure.empty() ? "estimate not usable" : report->failure;
    }
    double estimate_time_s = std::nan("");
    if (!row_failure.empty()) {
      f.push_back("0");
      f.push_back(CsvSafe(row_failure));
      // Every column after "failure" is empty but truth_cd_scale, which the
      // scenario gives without a run (so failures can be checked against
      // the drag draw); it is the last but one.
      const size_t before = 4 + definition.vary.size() + 2;
      for (size_t i = before; i + 2 + BoostColumns().size() < RunsColumns(definition).size(); ++i) f.push_back("");
      f.push_back(scenario ? Num(sim::DispersedCdScale(scenario->sim)) : std::string());
      f.push_back("");
    } else {
      const estimate::Report& r = *report;
      estimate_time_s = r.estimate_time_s;
      f.push_back("1");
      f.push_back("");
      f.push_back(Num(r.impact_error_km));
      f.push_back(Num(r.ellipse.cep50_m * 1e-3));
      f.push_back(Num(r.ellipse.cep90_m * 1e-3));
      f.push_back(Num(r.crlb_cep50_km));
      f.push_back(r.inside_90 ? "1" : "0");
      f.push_back(Num(r.nees));
      f.push_back(Num(r.position_error_m.norm()));
      f.push_back(Num(r.velocity_error_mps.norm()));
      for (int i = 0; i < 3; ++i) f.push_back(Num(r.position_error_m[i]));
      for (int i = 0; i < 3; ++i) f.push_back(Num(r.velocity_error_mps[i]));
      f.push_back(Num(r.rms_residual_px));
      f.push_back(result != nullptr ? Num(CentroidRms(*scenario, run, *result)) : std::string());
      f.push_back(Num(r.burnout_error_s));
      f.push_back(std::to_string(r.num_observations));
      f.push_back(r.crlb_correlated_cep50_km > 0.0 ? Num(r.crlb_correlated_cep50_km) : std::string());
      f.push_back(r.crlb_position_sigma_m > 0.0 ? Num(r.crlb_position_sigma_m) : std::string());
      f.push_back(Num(r.truth_cd_scale));
      f.push_back(r.crlb_with_pose_cep50_km > 0.0 ? Num(r.crlb_with_pose_cep50_km) : std::string());
    }
    const estimate::Report* boost = failure.empty() && run.boost_report ? &*run.boost_report : nullptr;
    if (boost != nullptr && boost->usable) {
      f.push_back("1");
      for (const double x : {boost->launch_point_error_m, boost->launch_time_error_s, boost->position_error_m.norm(),
                             boost->velocity_error_mps.norm(), boost->burnout_error_s, boost->impact_error_km,
                             boost->ellipse.cep50_m * 1e-3, boost->crlb_cep50_km, boost->nees}) {
        f.push_back(Num(x));
      }
      f.push_back(boost->inside_90 ? "1" : "0");
    } else {
      f.push_back(boost != nullptr ? "0" : "");
      for (size_t i = 1; i < BoostColumns().size(); ++i) f.push_back("");
    }
    f.push_back(Num(run_time_s, 6));
    f.push_back(Num(estimate_time_s, 6));
    IRTRACK_CHECK(f.size() == PartialColumns(definition).size()) << f.size() << " fields";
    lines += Join(f, ",") + "\n";
  }
  return lines;
}

JobLines ParsePartialRows(const CampaignDefinition& definition, const std::string& text, const std::string& name) {
  const std::vector<std::string> columns = PartialColumns(definition);
  const std::string header = Join(columns, ",");
  std::vector<std::string> lines = Split(text, '\n');
  lines.pop_back();  // after the last '\n': empty, or a torn line
  if (lines.empty() || lines[0] != header) {
    throw InputError(name + ": first line is not the header of this campaign's rows (expected '" + header + "')");
  }
  std::map<long long, std::map<std::string, std::string>> by_job;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> f = Split(lines[i], ',');
    if (f.size() != columns.size()) continue;  // torn by a kill: run again
    long long combination = -1, run = -1;
    try {
      combination = std::stoll(f[0]);
      run = std::stoll(f[1]);
    } catch (const std::exception&) {
      continue;
    }
    if (combination < 0 || combination >= definition.NumCombinations() || run < 0 || run >= definition.runs) {
      throw InputError(name + ":" + std::to_string(i + 1) + ": combination " + f[0] + ", run " + f[1] +
                       " is not in this campaign");
    }
    if (f[2] != std::to_string(CampaignSeed(definition.seed_base, run))) {
      throw InputError(name + ":" + std::to_string(i + 1) + ": seed " + f[2] + " is not run " + f[1] + "'s");
    }
    by_job[combination * definition.runs + run][f[3]] = lines[i] + "\n";
  }
  JobLines jobs;
  for (const auto& [job, methods] : by_job) {
    std::vector<std::string> rows;
    for (const std::string& m : definition.methods) {
      const auto it = methods.find(m);
      if (it == methods.end()) break;
      rows.push_back(it->second);
    }
    if (rows.size() == definition.methods.size()) jobs[job] = rows;
  }
  return jobs;
}

namespace {

// The first `keep` fields of a partial line, and its last two (timing).
std::string FirstFields(const std::string& line, size_t keep) {
  size_t p = 0;
  for (size_t i = 0; i < keep; ++i) {
    p = line.find(',', p);
    if (p == std::string::npos) return line;
    if (i + 1 < keep) ++p;
  }
  return line.substr(0, p);
}

std::string PartialText(const CampaignDefinition& definition, const JobLines& jobs) {
  std::string text = Join(PartialColumns(definition), ",") + "\n";
  for (const auto& [job, lines] : jobs) {
    for (const std::string& l : lines) text += l;
  }
  return text;
}

}  // namespace

std::string RunsCsv(const CampaignDefinition& definition, const JobLines& jobs) {
  const std::vector<std::string> columns = RunsColumns(definition);
  std::string text = Join(columns, ",") + "\n";
  for (const auto& [job, lines] : jobs) {
    for (const std::string& l : lines) text += FirstFields(l, columns.size()) + "\n";
  }
  return text;
}

std::string TimingCsv(const CampaignDefinition& definition, const JobLines& jobs) {
  std::string text = "combination,run,seed,method,run_time_s,estimate_time_s\n";
  const size_t n = PartialColumns(definition).size();
  for (const auto& [job, lines] : jobs) {
    for (const std::string& l : lines) {
      std::string line = l;
      if (!line.empty() && line.back() == '\n') line.pop_back();
      const std::vector<std::string> f = Split(line, ',');
      IRTRACK_CHECK(f.size() == n) << "partial line " << line;
      text += Join({f[0], f[1], f[2], f[3], f[n - 2], f[n - 1]}, ",") + "\n";
    }
  }
  return text;
}

double Quantile(std::vector<double> values, double probability) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double h = probability * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(values.size() - 1, lo + 1);
  const double fraction = h - static_cast<double>(lo);
  // Failed runs enter as +inf: a quantile they reach is +inf.
  if (std::isinf(values[hi])) return fraction > 0.0 ? values[hi] : values[lo];
  return values[lo] + fraction * (values[hi] - values[lo]);
}

NeesInterval MeanNeesInterval(long long n, int dof) {
  IRTRACK_CHECK(n > 0 && dof > 0) << "n " << n << " dof " << dof;
  const double k = static_cast<double>(dof) * static_cast<double>(n);
  return {estimate::ChiSquareQuantile(k, 0.025) / static_cast<double>(n),
          estimate::ChiSquareQuantile(k, 0.975) / static_cast<double>(n)};
}

std::vector<SummaryRow> Summarize(const CampaignDefinition& definition, const std::string& runs_csv) {
  const CsvTable t = CsvTable::Parse(runs_csv, "runs.csv");
  const size_t c_comb = t.Column("combination"), c_method = t.Column("method"), c_conv = t.Column("converged"),
               c_err = t.Column("impact_error_km"), c_nees = t.Column("nees"), c_in90 = t.Column("inside_90"),
               c_cep = t.Column("cep50_km"), c_crlb = t.Column("crlb_cep50_km"),
               c_pos = t.Column("position_error_m"), c_crlb_pos = t.Column("crlb_position_sigma_m"),
               c_crlb_pose = t.Column("crlb_with_pose_cep50_km");
  struct Sample {
    long long runs = 0, failures = 0, inside = 0;
    std::vector<double> err, nees, cep, crlb, ratio, crlb_pos, crlb_pose, ratio_pose;
    double pos_sum2 = 0.0;
    long long pos_n = 0;
  };
  std::map<std::pair<long long, std::string>, Sample> samples;
  for (size_t r = 0; r < t.rows(); ++r) {
    Sample& s = samples[{t.Integer(r, c_comb), t.Text(r, c_method)}];
    ++s.runs;
    if (t.Text(r, c_conv) != "1") {
      // A failure is worse than any error: it counts as +inf in the error
      // quantiles, so a method that fails often cannot look good on its
      // survivors.
      ++s.failures;
      s.err.push_back(std::numeric_limits<double>::infinity());
      s.ratio.push_back(std::numeric_limits<double>::infinity());
      s.ratio_pose.push_back(std::numeric_limits<double>::infinity());
      continue;
    }
    const double err = t.Number(r, c_err, true), nees = t.Number(r, c_nees, true),
                 cep = t.Number(r, c_cep, true), crlb = t.Number(r, c_crlb, true);
    if (std::isfinite(err)) s.err.push_back(err);
    if (std::isfinite(nees)) s.nees.push_back(nees);
    if (std::isfinite(cep)) s.cep.push_back(cep);
    if (std::isfinite(crlb)) s.crlb.push_back(crlb);
    if (std::isfinite(err) && std::isfinite(crlb) && crlb > 0.0) s.ratio.push_back(err / crlb);
    if (t.Text(r, c_in90) == "1") ++s.inside;
    const double pos = t.Number(r, c_pos, true), crlb_pos = t.Number(r, c_crlb_pos, true);
    if (std::isfinite(pos)) {
      s.pos_sum2 += pos * pos;
      ++s.pos_n;
    }
    if (std::isfinite(crlb_pos)) s.crlb_pos.push_back(crlb_pos);
    const double crlb_pose = t.Number(r, c_crlb_pose, true);
    if (std::isfinite(crlb_pose)) {
      s.crlb_pose.push_back(crlb_pose);
      if (std::isfinite(err) && crlb_pose > 0.0) s.ratio_pose.push_back(err / crlb_pose);
    }
  }
  std::vector<SummaryRow> rows;
  for (long long c = 0; c < definition.NumCombinations(); ++c) {
    for (const std::string& method : definition.methods) {
      const Sample& s = samples[{c, method}];
      SummaryRow row;
      row.combination = c;
      row.method = method;
      row.values = definition.CombinationValues(c);
      row.runs = s.runs;
      row.failures = s.failures;
      row.median_impact_error_km = Quantile(s.err, 0.5);
      row.p90_impact_error_km = Quantile(s.err, 0.9);
      const double nan = std::nan("");
      row.mean_nees = nan;
      row.nees_interval = {nan, nan};
      if (!s.nees.empty()) {
        double sum = 0.0;
        for (double x : s.nees) sum += x;
        row.mean_nees = sum / static_cast<double>(s.nees.size());
        row.nees_interval = MeanNeesInterval(static_cast<long long>(s.nees.size()));
        row.nees_consistent = row.mean_nees >= row.nees_interval.lo && row.mean_nees <= row.nees_interval.hi;
      }
      const long long converged = s.runs - s.failures;
      row.coverage_90 = converged > 0 ? static_cast<double>(s.inside) / static_cast<double>(converged) : nan;
      row.median_cep50_km = Quantile(s.cep, 0.5);
      row.median_crlb_cep50_km = Quantile(s.crlb, 0.5);
      row.median_ratio_to_crlb = Quantile(s.ratio, 0.5);
      row.rms_position_error_m = s.pos_n > 0 ? std::sqrt(s.pos_sum2 / static_cast<double>(s.pos_n)) : nan;
      row.median_crlb_position_sigma_m = Quantile(s.crlb_pos, 0.5);
      row.median_crlb_with_pose_cep50_km = Quantile(s.crlb_pose, 0.5);
      // Only with pose errors in every converged run (else failures alone
      // would make the median).
      row.median_ratio_to_crlb_with_pose =
          s.crlb_pose.empty() ? std::nan("") : Quantile(s.ratio_pose, 0.5);
      rows.push_back(row);
    }
  }
  return rows;
}

std::string SummaryCsv(const CampaignDefinition& definition, const std::vector<SummaryRow>& rows) {
  std::vector<std::string> header = {"combination", "method"};
  for (const VaryKey& v : definition.vary) header.push_back(v.key());
  for (const char* name : {"runs", "failures", "median_impact_error_km", "p90_impact_error_km", "mean_nees",
                           "nees_lo95", "nees_hi95", "nees_consistent", "coverage_90", "median_cep50_km",
                           "median_crlb_cep50_km", "median_ratio_to_crlb", "rms_position_error_m",
                           "median_crlb_position_sigma_m", "median_crlb_with_pose_cep50_km",
                           "median_ratio_to_crlb_with_pose"}) {
    header.push_back(name);
  }
  std::string text = Join(header, ",") + "\n";
  for (const SummaryRow& r : rows) {
    std::vector<std::string> f = {std::to_string(r.combination), r.method};
    f.insert(f.end(), r.values.begin(), r.values.end());
    f.push_back(std::to_string(r.runs));
    f.push_back(std::to_string(r.failures));
    for (double x : {r.median_impact_error_km, r.p90_impact_error_km, r.mean_nees, r.nees_interval.lo,
                     r.nees_interval.hi}) {
      f.push_back(Num(x));
    }
    f.push_back(std::isfinite(r.mean_nees) ? (r.nees_consistent ? "1" : "0") : "");
    for (double x : {r.coverage_90, r.median_cep50_km, r.median_crlb_cep50_km, r.median_ratio_to_crlb,
                     r.rms_position_error_m, r.median_crlb_position_sigma_m,
                     r.median_crlb_with_pose_cep50_km, r.median_ratio_to_crlb_with_pose}) {
      f.push_back(Num(x));
    }
    text += Join(f, ",") + "\n";
  }
  return text;
}

std::string SummaryTable(const CampaignDefinition& definition, const std::vector<SummaryRow>& rows) {
  std::vector<std::vector<std::string>> cells;
  std::vector<std::string> head = {"comb", "method"};
  for (const VaryKey& v : definition.vary) head.push_back(v.key());
  for (const char* h : {"runs", "fail", "median err km", "p90 err km", "mean NEES [95% if honest]", "in 90%",
                        "median CEP50 km", "median CRLB km", "err/CRLB"}) {
    head.push_back(h);
  }
  cells.push_back(head);
  auto fixed = [](double x, int decimals) {
    if (!std::isfinite(x)) return std::string("-");
    char b[64];
    std::snprintf(b, sizeof(b), "%.*f", decimals, x);
    return std::string(b);
  };
  for (const SummaryRow& r : rows) {
    std::vector<std::string> c = {std::to_string(r.combination), r.method};
    c.insert(c.end(), r.values.begin(), r.values.end());
    c.push_back(std::to_string(r.runs));
    c.push_back(std::to_string(r.failures));
    c.push_back(fixed(r.median_impact_error_km, 3));
    c.push_back(fixed(r.p90_impact_error_km, 3));
    c.push_back(std::isfinite(r.mean_nees) ? fixed(r.mean_nees, 1) + " [" + fixed(r.nees_interval.lo, 1) + ", " +
                                                 fixed(r.nees_interval.hi, 1) + "]" +
                                                 (r.nees_consistent ? "" : " !")
                                           : "-");
    c.push_back(std::isfinite(r.coverage_90) ? fixed(100.0 * r.coverage_90, 0) + " %" : "-");
    c.push_back(fixed(r.median_cep50_km, 3));
    c.push_back(fixed(r.median_crlb_cep50_km, 3));
    c.push_back(fixed(r.median_ratio_to_crlb, 2));
    cells.push_back(c);
  }
  std::vector<size_t> width(head.size(), 0);
  for (const auto& row : cells) {
    for (size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  }
  std::string out;
  for (const auto& row : cells) {
    std::string line;
    for (size_t i = 0; i < row.size(); ++i) {
      line += row[i] + std::string(width[i] - row[i].size() + 2, ' ');
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line + "\n";
  }
  out += "(\"!\": mean NEES outside its 95 % interval for honest covariances)\n";
  return out;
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
