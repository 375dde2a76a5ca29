// SPDX-License-Identifier: MIT
#include "report/campaign_report.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>

#include "apps/campaign.h"
#include "core/error.h"
#include "report/html.h"

namespace irtrack::report {
namespace {

namespace fs = std::filesystem;

// The contract's fixed columns (the varied keys sit between the named ones).
const std::vector<std::string> kRunsLead = {"combination", "run", "seed", "method"};
const std::vector<std::string> kRunsTail = {
    "converged",          "failure",          "impact_error_km", "cep50_km",         "cep90_km",
    "crlb_cep50_km",      "inside_90",        "nees",            "position_error_m", "velocity_error_mps",
    "rms_residual_px",    "centroid_rms_px",  "num_observations"};
const std::vector<std::string> kSummaryLead = {"combination", "method"};
const std::vector<std::string> kSummaryTail = {
    "runs",           "failures",        "median_impact_error_km", "p90_impact_error_km", "mean_nees",
    "nees_lo95",      "nees_hi95",       "nees_consistent",        "coverage_90",         "median_cep50_km",
    "median_crlb_cep50_km", "median_ratio_to_crlb"};
// NEES of a 6-state estimate with an honest covariance has mean 6.
constexpr double kStateDof = 6.0;

std::string Joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

// The varied keys of a table: the columns after `lead` up to `first_tail`.
std::vector<std::string> VariedKeys(const CsvTable& t, const std::vector<std::string>& lead,
                                    const std::string& first_tail, const std::string& contract) {
  const std::vector<std::string>& h = t.header();
  for (size_t i = 0; i < lead.size(); ++i) {
    if (i >= h.size() || h[i] != lead[i]) {
      throw InputError(t.name() + ": column " + std::to_string(i + 1) + " must be '" + lead[i] + "', got '" +
                       (i < h.size() ? h[i] : std::string("(none)")) + "' (expected the columns " + contract + ")");
    }
  }
  const auto end = std::find(h.begin(), h.end(), first_tail);
  if (end == h.end()) {
    throw InputError(t.name() + ": missing column '" + first_tail + "' (expected the columns " + contract + ")");
  }
  return std::vector<std::string>(h.begin() + static_cast<long>(lead.size()), end);
}

void RequireColumns(const CsvTable& t, const std::vector<std::string>& columns, const std::string& contract) {
  for (const std::string& c : columns) {
    if (!t.HasColumn(c)) {
      throw InputError(t.name() + ": missing column '" + c + "' (expected the columns " + contract + ")");
    }
  }
}

// The median of the finite values, by the same quantile summary.csv uses.
double Median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  return apps::Quantile(std::move(v), 0.5);
}

Color MethodColor(const std::string& method, size_t index) {
  if (method == "subpixel") return Color::kBlue;
  if (method == "paper") return Color::kOrange;
  const Color others[] = {Color::kPurple, Color::kBrown, Color::kPink, Color::kOlive, Color::kCyan};
  return others[index % std::size(others)];
}

std::vector<std::string> Unique(const CsvTable& t, size_t column) {
  std::vector<std::string> out;
  for (size_t i = 0; i < t.rows(); ++i) {
    if (std::find(out.begin(), out.end(), t.Text(i, column)) == out.end()) out.push_back(t.Text(i, column));
  }
  return out;
}

bool ParseDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

Plot BasePlot(const ReportOptions& o, std::string title, std::string x_label, std::string y_label) {
  Plot p;
  p.title = std::move(title);
  p.x_label = std::move(x_label);
  p.y_label = std::move(y_label);
  p.width_px = o.plot_width_px;
  p.height_px = o.plot_height_px;
  return p;
}

// Positions of a varied key's values on the x axis: the numbers themselves
// when every value is a number, else categories 0, 1, ...
struct KeyAxis {
  std::vector<std::string> values;  // in order of first appearance (categories) or ascending
  std::vector<double> position;     // per value
  bool numeric = true;
  double Position(const std::string& v) const {
    const auto it = std::find(values.begin(), values.end(), v);
    return it == values.end() ? std::nan("") : position[static_cast<size_t>(it - values.begin())];
  }
};

KeyAxis MakeKeyAxis(const CsvTable& runs, size_t column) {
  KeyAxis axis;
  axis.values = Unique(runs, column);
  for (const std::string& v : axis.values) {
    double x = 0.0;
    if (!ParseDouble(v, &x)) axis.numeric = false;
  }
  if (axis.numeric) {
    std::sort(axis.values.begin(), axis.values.end(), [](const std::string& a, const std::string& b) {
      return std::strtod(a.c_str(), nullptr) < std::strtod(b.c_str(), nullptr);
    });
    for (const std::string& v : axis.values) axis.position.push_back(std::strtod(v.c_str(), nullptr));
  } else {
    for (size_t i = 0; i < axis.values.size(); ++i) axis.position.push_back(static_cast<double>(i));
  }
  return axis;
}

// What an error figure plots: a runs.csv error column against a varied key
// (or the run number), a statistic of it per value and method, and the
// Cramer-Rao bound column beside it.
struct ErrorFigureSpec {
  std::string error_column, bound_column;
  std::string noun;          // "Impact error"
  std::string y_label;       // with its unit
  std::string bound_label;   // legend entry of the bound
  bool rms = false;          // the statistic: false median, true root mean square
  std::string caption_what;  // caption: what the error and the bound are
};

ErrorFigureSpec ImpactErrorSpec() {
  return {"impact_error_km", "crlb_cep50_km", "Impact error", "impact error [km]", "CRLB CEP50, median", false,
          "Impact error of every converged run (runs.csv impact_error_km), the median per value and method, and the "
          "median Cramér-Rao CEP50 of the same runs (crlb_cep50_km; a CEP50 is the median miss distance, so this is "
          "what the median error would be at the bound)."};
}

// Present in runs.csv from the campaign version that added
// crlb_position_sigma_m; older campaign directories have no such figure.
ErrorFigureSpec PositionErrorSpec() {
  return {"position_error_m", "crlb_position_sigma_m", "Position error at the epoch", "position error [m]",
          "CRLB sqrt(trace), median", true,
          "Error of the estimated position at the epoch (runs.csv position_error_m, its norm) of every converged run, "
          "its root mean square per value and method, and the median Cramér-Rao bound on that RMS "
          "(crlb_position_sigma_m, the square root of the trace of the bound's position block). Unlike the impact "
          "error it does not carry the terminal-phase drag, so it shows what the viewing geometry and the centroids "
          "allow."};
}

double Rms(const std::vector<double>& v) {
  double sum = 0.0;
  size_t n = 0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    sum += x * x;
    ++n;
  }
  return n > 0 ? std::sqrt(sum / static_cast<double>(n)) : std::nan("");
}

// An error column against one varied key (or, with key_column < 0, against
// the run number).
ReportFigure ErrorFigure(const CampaignData& c, const std::string& key, long key_column, const ReportOptions& o,
                         const ErrorFigureSpec& spec) {
  const CsvTable& r = c.runs;
  const size_t c_method = r.Column("method"), c_err = r.Column(spec.error_column), c_conv = r.Column("converged"),
               c_crlb = r.Column(spec.bound_column), c_run = r.Column("run");
  const std::string stat = spec.rms ? "RMS" : "median";
  auto statistic = [&](const std::vector<double>& v) { return spec.rms ? Rms(v) : Median(v); };
  const std::vector<std::string> methods = Unique(r, c_method);
  KeyAxis axis;
  if (key_column >= 0) {
    axis = MakeKeyAxis(r, static_cast<size_t>(key_column));
  } else {
    axis = MakeKeyAxis(r, c_run);
    axis.numeric = true;
  }
  const double span = axis.position.empty()
                          ? 1.0
                          : std::max(1e-12, *std::max_element(axis.position.begin(), axis.position.end()) -
                                                *std::min_element(axis.position.begin(), axis.position.end()));
  // Methods side by side about each value, so their points do not hide each other.
  const double step = key_column < 0 ? 0.0 : axis.numeric ? (axis.values.size() > 1 ? 0.012 * span : 0.05) : 0.12;
  Plot p = BasePlot(o, key_column >= 0 ? spec.noun + " against " + key : spec.noun + " of each run",
                    key_column >= 0 ? key : "run", spec.y_label);
  if (!axis.numeric) p.x_categories = axis.values;
  p.legend = LegendPosition::kTopRight;
  const size_t key_col = key_column >= 0 ? static_cast<size_t>(key_column) : c_run;
  for (size_t mi = 0; mi < methods.size(); ++mi) {
    const double shift = (static_cast<double>(mi) - 0.5 * static_cast<double>(methods.size() - 1)) * step;
    Series points;
    points.label = methods[mi] + ", each run";
    points.mark = Mark::kPoints;
    points.symbol_scale = 1.4;
    points.color = MethodColor(methods[mi], mi);
    std::map<std::string, std::vector<double>> per_value;
    for (size_t i = 0; i < r.rows(); ++i) {
      if (r.Text(i, c_method) != methods[mi] || !CellFlag(r, i, c_conv)) continue;
      const double e = CellNumber(r, i, c_err);
      points.x.push_back(axis.Position(r.Text(i, key_col)) + shift);
      points.y.push_back(e);
      per_value[r.Text(i, key_col)].push_back(e);
    }
    p.series.push_back(std::move(points));
    Series central;
    central.label = methods[mi] + ", " + stat;
    central.mark = Mark::kLinePoints;
    central.color = MethodColor(methods[mi], mi);
    central.symbol_scale = 2.0;
    if (key_column >= 0) {
      for (size_t v = 0; v < axis.values.size(); ++v) {
        central.x.push_back(axis.position[v] + shift);
        central.y.push_back(statistic(per_value[axis.values[v]]));
      }
    } else {
      std::vector<double> all;
      for (auto& [value, errors] : per_value) all.insert(all.end(), errors.begin(), errors.end());
      const double m = statistic(all);
      central.mark = Mark::kDashed;
      central.x = {axis.position.front(), axis.position.back()};
      central.y = {m, m};
    }
    p.series.push_back(std::move(central));
  }
  // The bound, per value: the median over the runs. The subpixel rows carry
  // it (both methods are bounded by the same data).
  const bool have_subpixel = std::find(methods.begin(), methods.end(), "subpixel") != methods.end();
  std::map<std::string, std::vector<double>> crlb;
  for (size_t i = 0; i < r.rows(); ++i) {
    if (have_subpixel && r.Text(i, c_method) != "subpixel") continue;
    crlb[r.Text(i, key_col)].push_back(CellNumber(r, i, c_crlb));
  }
  Series bound;
  bound.label = spec.bound_label;
  bound.color = Color::kGreen;
  bound.width = 2.5;
  if (key_column >= 0) {
    bound.mark = Mark::kLinePoints;
    for (size_t v = 0; v < axis.values.size(); ++v) {
      bound.x.push_back(axis.position[v]);
      bound.y.push_back(Median(crlb[axis.values[v]]));
    }
  } else {
    std::vector<double> all;
    for (auto& [value, b] : crlb) all.insert(all.end(), b.begin(), b.end());
    const double m = Median(all);
    bound.mark = Mark::kLine;
    bound.x = {axis.position.front(), axis.position.back()};
    bound.y = {m, m};
  }
  p.series.push_back(std::move(bound));
  p.log_y = SpansADecade(p);
  std::string caption = spec.caption_what;
  if (key_column >= 0) {
    caption += " Against " + key + "; methods are drawn side by side about each value. The y axis is logarithmic "
               "when the values span a factor of 10 or more.";
  } else {
    caption += " Per run; the dashed line is the " + stat + " of each method.";
  }
  if (c.varied_keys.size() > 1 && key_column >= 0) caption += " Runs of all values of the other varied keys are pooled.";
  std::string lower = spec.noun;
  if (!lower.empty()) lower[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(lower[0])));
  return {spec.noun, lower + " against " + (key_column >= 0 ? key : std::string("run")), caption, std::move(p)};
}

struct Combinations {
  std::vector<std::string> ids;
  std::vector<std::string> labels;
};

Combinations CombinationAxis(const CampaignData& c) {
  const CsvTable& s = c.summary;
  Combinations out;
  out.ids = Unique(s, s.Column("combination"));
  std::vector<std::string> described;
  size_t chars = 0;
  for (const std::string& id : out.ids) {
    std::string label;
    for (size_t i = 0; i < s.rows(); ++i) {
      if (s.Text(i, 0) != id) continue;
      for (const std::string& k : c.varied_keys) label += (label.empty() ? "" : "/") + s.Text(i, s.Column(k));
      break;
    }
    chars += label.size() + 2;
    described.push_back(label.empty() ? id : label);
  }
  // Values as labels when they fit along the axis, else the combination ids.
  out.labels = chars <= 90 ? described : out.ids;
  return out;
}

ReportFigure PerCombinationFigure(const CampaignData& c, const ReportOptions& o, const std::string& title,
                                  const std::string& y_label, const std::string& column,
                                  const std::string& lo_column, const std::string& hi_column, double reference,
                                  const std::string& reference_label, bool log_y, const std::string& caption) {
  const CsvTable& s = c.summary;
  const Combinations combos = CombinationAxis(c);
  const size_t c_method = s.Column("method"), c_value = s.Column(column), c_comb = s.Column("combination");
  const std::vector<std::string> methods = Unique(s, c_method);
  Plot p = BasePlot(o, title,
                    c.varied_keys.empty() ? "combination"
                                          : (combos.labels == combos.ids ? "combination (summary.csv)"
                                                                         : "combination: " + [&] {
                                                                             std::string k;
                                                                             for (const std::string& v : c.varied_keys)
                                                                               k += (k.empty() ? "" : " / ") + v;
                                                                             return k;
                                                                           }()),
                    y_label);
  p.x_categories = combos.labels;
  for (size_t mi = 0; mi < methods.size(); ++mi) {
    const double shift = (static_cast<double>(mi) - 0.5 * static_cast<double>(methods.size() - 1)) * 0.12;
    ErrorBars bars;
    Series points;
    bars.label = methods[mi];
    bars.color = points.color = MethodColor(methods[mi], mi);
    points.label = methods[mi];
    points.mark = Mark::kLinePoints;
    points.symbol_scale = 2.0;
    for (size_t i = 0; i < s.rows(); ++i) {
      if (s.Text(i, c_method) != methods[mi]) continue;
      const auto it = std::find(combos.ids.begin(), combos.ids.end(), s.Text(i, c_comb));
      const double x = static_cast<double>(it - combos.ids.begin()) + shift;
      // A median ratio the failures reach (inf) has no point: NaN, as an
      // empty cell, so a line breaks there instead of bridging it.
      const double cell = CellNumber(s, i, c_value);
      const double y = std::isfinite(cell) ? cell : std::nan("");
      if (!lo_column.empty()) {
        bars.x.push_back(x);
        bars.y.push_back(y);
        bars.lo.push_back(CellNumber(s, i, s.Column(lo_column)));
        bars.hi.push_back(CellNumber(s, i, s.Column(hi_column)));
      } else {
        points.x.push_back(x);
        points.y.push_back(y);
      }
    }
    if (!lo_column.empty()) {
      p.error_bars.push_back(std::move(bars));
    } else {
      p.series.push_back(std::move(points));
    }
  }
  Series ref;
  ref.label = reference_label;
  ref.mark = Mark::kDashed;
  ref.color = Color::kGray;
  ref.x = {-0.5, static_cast<double>(combos.ids.size()) - 0.5};
  ref.y = {reference, reference};
  p.series.push_back(std::move(ref));
  p.log_y = log_y && SpansADecade(p);
  if (!log_y) {
    double hi = reference;
    for (const Series& series : p.series) {
      for (double y : series.y) hi = std::isfinite(y) ? std::max(hi, y) : hi;
    }
    p.y_range = Range{0.0, 1.02 * hi};  // a fraction: from 0
  }
  return {"Consistency per combination", title, caption, std::move(p)};
}

}  // namespace

double CellNumber(const CsvTable& t, size_t row, size_t column) {
  const std::string& s = t.Text(row, column);
  if (s.empty() || s == "nan" || s == "NaN" || s == "-") return std::nan("");
  // summary.csv writes a quantile that the failed runs reach as inf.
  if (s == "inf") return std::numeric_limits<double>::infinity();
  return t.Number(row, column, true);
}

bool CellFlag(const CsvTable& t, size_t row, size_t column) {
  const std::string& s = t.Text(row, column);
  if (s == "1" || s == "true" || s == "yes") return true;
  if (s == "0" || s == "false" || s == "no") return false;
  throw InputError(t.name() + ":" + std::to_string(row + 2) + ": column '" + t.header()[column] +
                   "' must be 1/0, true/false or yes/no, got '" + s + "'");
}

bool LooksLikeCampaignDir(const fs::path& dir) {
  return fs::is_regular_file(dir / "runs.csv") || fs::is_regular_file(dir / "summary.csv");
}

CampaignData ReadCampaignDir(const fs::path& dir) {
  CampaignData c;
  c.dir = dir;
  for (const char* f : {"runs.csv", "summary.csv"}) {
    if (!fs::is_regular_file(dir / f)) {
      throw InputError((dir / f).string() + ": missing; a campaign directory (irtrack campaign --out) holds "
                                            "runs.csv and summary.csv");
    }
  }
  c.runs = CsvTable::Read(dir / "runs.csv");
  c.summary = CsvTable::Read(dir / "summary.csv");
  const std::string runs_contract = Joined(kRunsLead) + ",<varied keys>," + Joined(kRunsTail) + ",...";
  const std::string summary_contract = Joined(kSummaryLead) + ",<varied keys>," + Joined(kSummaryTail);
  c.varied_keys = VariedKeys(c.runs, kRunsLead, kRunsTail.front(), runs_contract);
  RequireColumns(c.runs, kRunsTail, runs_contract);
  const std::vector<std::string> summary_keys = VariedKeys(c.summary, kSummaryLead, kSummaryTail.front(), summary_contract);
  RequireColumns(c.summary, kSummaryTail, summary_contract);
  if (summary_keys != c.varied_keys) {
    throw InputError(c.summary.name() + ": varied keys '" + Joined(summary_keys) + "' differ from runs.csv's '" +
                     Joined(c.varied_keys) + "'");
  }
  if (c.runs.rows() == 0) throw InputError(c.runs.name() + ": no runs");
  if (c.summary.rows() == 0) throw InputError(c.summary.name() + ": no combinations");
  // Parse every cell the plots use now, so a garbled one is an error before
  // anything is drawn.
  for (size_t i = 0; i < c.runs.rows(); ++i) {
    CellFlag(c.runs, i, c.runs.Column("converged"));
    for (const char* col : {"impact_error_km", "crlb_cep50_km", "nees"}) CellNumber(c.runs, i, c.runs.Column(col));
  }
  for (size_t i = 0; i < c.summary.rows(); ++i) {
    for (const char* col : {"mean_nees", "nees_lo95", "nees_hi95", "coverage_90", "median_ratio_to_crlb"}) {
      CellNumber(c.summary, i, c.summary.Column(col));
    }
  }
  return c;
}

std::vector<ReportFigure> CampaignFigures(const CampaignData& c, const ReportOptions& o) {
  std::vector<ReportFigure> out;
  std::vector<ErrorFigureSpec> specs = {ImpactErrorSpec()};
  if (c.runs.HasColumn("crlb_position_sigma_m")) specs.push_back(PositionErrorSpec());
  for (const ErrorFigureSpec& spec : specs) {
    if (c.varied_keys.empty()) {
      out.push_back(ErrorFigure(c, "", -1, o, spec));
    } else {
      for (const std::string& key : c.varied_keys) {
        out.push_back(ErrorFigure(c, key, static_cast<long>(c.runs.Column(key)), o, spec));
      }
    }
  }
  out.push_back(PerCombinationFigure(
      c, o, "Mean NEES per combination", "mean state NEES (6 dof)", "mean_nees", "nees_lo95", "nees_hi95",
      kStateDof, "6 (honest covariance)", true,
      "Mean normalised estimation error squared of the 6-state per combination and method (summary.csv "
      "mean_nees) with its 95 % interval (nees_lo95 to nees_hi95); an honest covariance gives 6."));
  out.push_back(PerCombinationFigure(
      c, o, "Coverage of the 90 % ellipse", "fraction of runs with the truth inside", "coverage_90", "", "", 0.9,
      "0.9 (nominal)", false,
      "Share of the runs whose true impact lies inside the predicted 90 % ellipse (summary.csv coverage_90)."));
  out.push_back(PerCombinationFigure(
      c, o, "Median impact error over the Cramér-Rao CEP50", "median error / CRLB CEP50", "median_ratio_to_crlb", "",
      "", 1.0, "1 (at the bound)", true,
      "Median ratio of the impact error to the Cramér-Rao CEP50 of the same run (summary.csv "
      "median_ratio_to_crlb); 1 means the fit uses what the data hold."));
  return out;
}

std::string CampaignReportHtml(const CampaignData& c, const ReportOptions& o) {
  HtmlPage page("irtrack campaign report");
  std::string keys;
  for (const std::string& k : c.varied_keys) keys += (keys.empty() ? "" : ", ") + k;
  const size_t c_conv = c.runs.Column("converged");
  size_t failed = 0;
  for (size_t i = 0; i < c.runs.rows(); ++i) failed += CellFlag(c.runs, i, c_conv) ? 0 : 1;
  page.Paragraph("Campaign directory " + fs::absolute(c.dir).lexically_normal().string() + ": " + std::to_string(c.runs.rows()) +
                 " rows in runs.csv (one per run and method), " + std::to_string(failed) + " not converged, " +
                 std::to_string(c.summary.rows()) + " rows in summary.csv. Varied keys: " +
                 (keys.empty() ? "none" : keys) + ". Every figure and number below is read from these files.");
  AppendFigures(CampaignFigures(c, o), &page);
  page.Heading(2, "Summary (summary.csv)");
  Table summary;
  summary.header = c.summary.header();
  for (size_t i = 0; i < c.summary.rows(); ++i) {
    std::vector<std::string> row;
    for (size_t j = 0; j < summary.header.size(); ++j) row.push_back(c.summary.Text(i, j));
    summary.rows.push_back(std::move(row));
  }
  page.AddTable(summary);
  if (failed > 0) {
    constexpr size_t kMaxListed = 100;  // rows of the failure table; the rest are counted
    page.Heading(2, "Runs that did not converge (runs.csv)");
    Table t;
    t.header = {"combination", "run", "seed", "method", "failure"};
    const size_t c_fail = c.runs.Column("failure");
    for (size_t i = 0; i < c.runs.rows() && t.rows.size() < kMaxListed; ++i) {
      if (CellFlag(c.runs, i, c_conv)) continue;
      t.rows.push_back({c.runs.Text(i, 0), c.runs.Text(i, 1), c.runs.Text(i, 2), c.runs.Text(i, 3),
                        c.runs.Text(i, c_fail)});
    }
    if (failed > t.rows.size()) {
      t.caption = "The first " + std::to_string(t.rows.size()) + " of " + std::to_string(failed);
    }
    page.AddTable(t);
  }
  return page.Render();
}

}  // namespace irtrack::report
