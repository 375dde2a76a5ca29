// SPDX-License-Identifier: MIT
// The campaign's tables (apps/campaign.h): the rows one job writes
// (RunCampaignJob), runs.partial.csv read back, runs.csv and timing.csv, the
// statistics of summary.csv and the printed summary table. The definition,
// the campaign directory, the scheduler and the merge are campaign.cc's.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>

#include "apps/campaign.h"
#include "apps/pipeline.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/strings.h"
#include "detect/scoring.h"
#include "estimate/impact.h"
#include "sim/scenario.h"

namespace irtrack::apps {

namespace {

using Clock = std::chrono::steady_clock;

// The boost fit's figures, on every row of a run (estimate/evaluation/report.h).
const std::vector<std::string>& BoostColumns() {
  static const std::vector<std::string> columns = {
      "boost_converged",          "boost_launch_point_error_m",  "boost_launch_time_error_s",
      "boost_burnout_position_error_m", "boost_burnout_velocity_error_mps", "boost_burnout_time_error_s",
      "boost_impact_error_km",    "boost_cep50_km",              "boost_crlb_cep50_km",
      "boost_nees",               "boost_truth_in_90_ellipse"};
  return columns;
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

}  // namespace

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

}  // namespace

std::string PartialText(const CampaignDefinition& definition, const JobLines& jobs) {
  std::string text = Join(PartialColumns(definition), ",") + "\n";
  for (const auto& [job, lines] : jobs) {
    for (const std::string& l : lines) text += l;
  }
  return text;
}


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

}  // namespace irtrack::apps
