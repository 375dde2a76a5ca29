// SPDX-License-Identifier: MIT
#include "report/campaign_report.h"

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <functional>

#include "core/error.h"
#include "core/output_dir.h"
#include "tests/testutil/testutil.h"

namespace irtrack::report {
namespace {

namespace fs = std::filesystem;

const char kRunsTail[] =
    "converged,failure,impact_error_km,cep50_km,cep90_km,crlb_cep50_km,inside_90,nees,position_error_m,"
    "velocity_error_mps,pos_err_x_m,pos_err_y_m,pos_err_z_m,vel_err_x_mps,vel_err_y_mps,vel_err_z_mps,"
    "rms_residual_px,centroid_rms_px,burnout_error_s,num_observations,run_time_s";
const char kSummaryTail[] =
    "runs,failures,median_impact_error_km,p90_impact_error_km,mean_nees,nees_lo95,nees_hi95,nees_consistent,"
    "coverage_90,median_cep50_km,median_crlb_cep50_km,median_ratio_to_crlb";

// A campaign over one key (values 4, 10, 30) or none, 5 runs per value and
// both methods; run 2 of the paper method at the last value fails. Impact
// error of run r at value v: (r + 1) * 0.01 / v km (paper: twice that).
void WriteFakeCampaign(const fs::path& dir, const std::vector<std::string>& values, const std::string& key) {
  std::string runs = "combination,run,seed,method," + (key.empty() ? "" : key + ",") + kRunsTail + "\n";
  std::string summary = "combination,method," + (key.empty() ? "" : key + ",") + kSummaryTail + "\n";
  for (size_t c = 0; c < values.size(); ++c) {
    const double v = !key.empty() && std::isdigit(static_cast<unsigned char>(values[c][0])) ? std::stod(values[c]) : 1.0;
    for (const std::string method : {"subpixel", "paper"}) {
      const double factor = method == "paper" ? 2.0 : 1.0;
      for (int r = 0; r < 5; ++r) {
        const bool failed = method == "paper" && r == 2 && c + 1 == values.size();
        const double err = (r + 1) * 0.01 / v * factor;
        runs += std::to_string(c) + "," + std::to_string(r) + "," + std::to_string(100 + r) + "," + method + "," +
                (key.empty() ? "" : values[c] + ",") + (failed ? "0,no_convergence,nan" : "1,," + std::to_string(err)) +
                ",0.02,0.05," + std::to_string(0.02 / v) + ",1,7.5,40,0.2,1,2,3,0.1,0.1,0.1,0.03,0.03,0.25,900,1.5\n";
      }
      summary += std::to_string(c) + "," + method + "," + (key.empty() ? "" : values[c] + ",") + "5," +
                 (method == "paper" && c + 1 == values.size() ? "1," : "0,") + std::to_string(0.03 / v * factor) +
                 ",0.05,7.5,4.8,7.4,0,0.8,0.02," + std::to_string(0.02 / v) + ",1.5\n";
    }
  }
  WriteFileAtomically(dir / "runs.csv", runs);
  WriteFileAtomically(dir / "summary.csv", summary);
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(ReadCampaignDir, FindsTheVariedKeys) {
  testutil::TempDir dir;
  WriteFakeCampaign(dir.path(), {"4", "10", "30"}, "satellites[0].longitude_deg");
  EXPECT_TRUE(LooksLikeCampaignDir(dir.path()));
  const CampaignData c = ReadCampaignDir(dir.path());
  EXPECT_EQ(c.varied_keys, std::vector<std::string>{"satellites[0].longitude_deg"});
  EXPECT_EQ(c.runs.rows(), 30u);
  EXPECT_EQ(c.summary.rows(), 6u);
}

TEST(ReadCampaignDir, BadFilesAreNamed) {
  testutil::TempDir dir;
  EXPECT_NE(ErrorOf([&] { ReadCampaignDir(dir.path()); }).find("runs.csv: missing"), std::string::npos);
  WriteFakeCampaign(dir.path(), {"4", "10"}, "k");
  // A column of the contract missing.
  const std::string runs = ReadFile(dir.path() / "runs.csv");
  std::string no_nees = runs;
  no_nees.replace(no_nees.find(",nees,"), 6, ",neesx,");
  WriteFileAtomically(dir.path() / "runs.csv", no_nees);
  std::string e = ErrorOf([&] { ReadCampaignDir(dir.path()); });
  EXPECT_NE(e.find("runs.csv: missing column 'nees'"), std::string::npos) << e;
  // A garbled number: file, line and column.
  std::string garbled = runs;
  const size_t at_error = garbled.find(",1,,0.002500,");  // run 0 at value 4
  ASSERT_NE(at_error, std::string::npos);
  garbled.replace(at_error, 13, ",1,,abc,");
  WriteFileAtomically(dir.path() / "runs.csv", garbled);
  e = ErrorOf([&] { ReadCampaignDir(dir.path()); });
  EXPECT_NE(e.find("runs.csv:2"), std::string::npos) << e;
  EXPECT_NE(e.find("impact_error_km"), std::string::npos) << e;
  // Different varied keys in the two files.
  WriteFileAtomically(dir.path() / "runs.csv", runs);
  std::string summary = ReadFile(dir.path() / "summary.csv");
  summary.replace(0, summary.find(",runs,"), "combination,method,other");
  WriteFileAtomically(dir.path() / "summary.csv", summary);
  e = ErrorOf([&] { ReadCampaignDir(dir.path()); });
  EXPECT_NE(e.find("summary.csv: varied keys 'other' differ from runs.csv's 'k'"), std::string::npos) << e;
  // A bad flag.
  WriteFakeCampaign(dir.path(), {"4"}, "k");
  std::string flag = ReadFile(dir.path() / "runs.csv");
  const size_t at = flag.find(",1,,", flag.find('\n'));
  flag.replace(at, 4, ",maybe,,");
  WriteFileAtomically(dir.path() / "runs.csv", flag);
  e = ErrorOf([&] { ReadCampaignDir(dir.path()); });
  EXPECT_NE(e.find("'converged' must be"), std::string::npos) << e;
}

TEST(CampaignFigures, ImpactErrorAgainstTheKeyWithMediansAndTheBound) {
  testutil::TempDir dir;
  WriteFakeCampaign(dir.path(), {"30", "4", "10"}, "satellites[0].longitude_deg");
  const CampaignData c = ReadCampaignDir(dir.path());
  const std::vector<ReportFigure> figures = CampaignFigures(c, ReportOptions{});
  ASSERT_EQ(figures.size(), 4u);  // impact error per key, NEES, coverage, ratio to CRLB
  const Plot& p = figures[0].plot;
  EXPECT_TRUE(p.log_y);
  EXPECT_EQ(p.x_label, "satellites[0].longitude_deg");
  EXPECT_TRUE(p.x_categories.empty());  // numeric key
  // Series: subpixel runs, subpixel median, paper runs, paper median, CRLB.
  ASSERT_EQ(p.series.size(), 5u);
  EXPECT_EQ(p.series[0].y.size(), 15u);
  EXPECT_EQ(p.series[2].y.size(), 14u);  // one failed paper run is left out
  // Medians in ascending key order 4, 10, 30: run 3 of 5 -> 0.03 / v.
  ASSERT_EQ(p.series[1].y.size(), 3u);
  EXPECT_NEAR(p.series[1].y[0], 0.03 / 4, 1e-6);
  EXPECT_NEAR(p.series[1].y[1], 0.03 / 10, 1e-6);
  EXPECT_NEAR(p.series[1].y[2], 0.03 / 30, 1e-6);
  // The paper median at 30 is over runs 1, 2, 4, 5: (0.04 + 0.08) / 2 / 30 x 2... = (2+4)/2 * 0.02 / 30.
  EXPECT_NEAR(p.series[3].y[2], 0.5 * (0.04 + 0.08) / 30, 1e-6);
  // Methods side by side: subpixel left of the value, paper right.
  EXPECT_LT(p.series[1].x[0], 4.0);
  EXPECT_GT(p.series[3].x[0], 4.0);
  const Series& bound = p.series[4];
  EXPECT_EQ(bound.label, "CRLB CEP50, median");
  EXPECT_EQ(bound.x, (std::vector<double>{4, 10, 30}));
  EXPECT_NEAR(bound.y[0], 0.02 / 4, 1e-6);
  // NEES per combination with its interval.
  const Plot& nees = figures[1].plot;
  ASSERT_EQ(nees.error_bars.size(), 2u);
  EXPECT_EQ(nees.error_bars[0].y, (std::vector<double>{7.5, 7.5, 7.5}));
  EXPECT_EQ(nees.error_bars[0].lo, (std::vector<double>{4.8, 4.8, 4.8}));
  EXPECT_EQ(nees.error_bars[0].hi, (std::vector<double>{7.4, 7.4, 7.4}));
  EXPECT_EQ(nees.x_categories, (std::vector<std::string>{"30", "4", "10"}));  // summary.csv order
  EXPECT_EQ(figures[2].plot.series[0].y, (std::vector<double>{0.8, 0.8, 0.8}));
}

// summary.csv writes a quantile the failed runs reach as inf (a
// combination where most runs failed): the page is still drawn, without
// that point.
TEST(CampaignFigures, AnInfiniteMedianRatioIsLeftOut) {
  testutil::TempDir dir;
  WriteFakeCampaign(dir.path(), {"4", "10", "30"}, "satellites[0].longitude_deg");
  std::string summary = ReadFile(dir.path() / "summary.csv");
  const size_t last = summary.rfind(",1.5\n");
  ASSERT_NE(last, std::string::npos);
  summary.replace(last, 5, ",inf\n");
  WriteFileAtomically(dir.path() / "summary.csv", summary);
  const CampaignData c = ReadCampaignDir(dir.path());
  const std::vector<ReportFigure> figures = CampaignFigures(c, ReportOptions{});
  const Plot& ratio = figures.back().plot;
  ASSERT_EQ(ratio.series.size(), 3u);  // subpixel, paper, the line at 1
  ASSERT_EQ(ratio.series[1].y.size(), 3u);
  EXPECT_TRUE(std::isfinite(ratio.series[1].y[1]));
  EXPECT_TRUE(std::isnan(ratio.series[1].y[2]));  // a gap in the line, not a point at inf
}

TEST(CampaignFigures, TextValuesAndNoVariedKey) {
  testutil::TempDir dir;
  WriteFakeCampaign(dir.path(), {"1"}, "");
  const CampaignData none = ReadCampaignDir(dir.path());
  EXPECT_TRUE(none.varied_keys.empty());
  const std::vector<ReportFigure> figures = CampaignFigures(none, ReportOptions{});
  ASSERT_EQ(figures.size(), 4u);
  EXPECT_EQ(figures[0].plot.x_label, "run");
  // Text values of a key: categories on the x axis.
  WriteFakeCampaign(dir.path(), {"fast", "slow"}, "render.mode");
  const CampaignData text = ReadCampaignDir(dir.path());
  const Plot p = CampaignFigures(text, ReportOptions{})[0].plot;
  EXPECT_EQ(p.x_categories, (std::vector<std::string>{"fast", "slow"}));
  EXPECT_EQ(p.series[1].y.size(), 2u);
}

TEST(CampaignReportHtml, EveryFigureIsAnEmbeddedImage) {
  testutil::TempDir dir;
  WriteFakeCampaign(dir.path(), {"4", "10", "30"}, "satellites[0].longitude_deg");
  const std::string html = CampaignReportHtml(ReadCampaignDir(dir.path()), ReportOptions{});
  size_t images = 0;
  for (size_t at = html.find("<img "); at != std::string::npos; at = html.find("<img ", at + 1)) ++images;
  EXPECT_EQ(images, 4u);
  EXPECT_NE(html.find("data-images-expected=\"4\""), std::string::npos);
  EXPECT_NE(html.find("<th>median_ratio_to_crlb</th>"), std::string::npos);
  EXPECT_NE(html.find("no_convergence"), std::string::npos);  // the failure table
}

}  // namespace
}  // namespace irtrack::report
