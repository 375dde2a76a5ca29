// SPDX-License-Identifier: MIT
// Unit tests of apps/campaign.h that run no pipeline: definitions, seeds,
// the partial file, the summary statistics.
#include "apps/campaign.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <functional>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/output_dir.h"
#include "tests/testutil/testutil.h"

namespace irtrack::apps {
namespace {

CampaignDefinition TwoByThree() {
  CampaignDefinition d;
  d.scenario_file = "x.yaml";
  d.scenario_text = "a: 1\n";
  d.runs = 3;
  d.seed_base = 11;
  d.vary.push_back(ParseVaryArgument("render.optics.psf_sigma_px=0.7,1.0"));
  return d;
}

std::string ExpectConfigError(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ConfigError";
  return "";
}

TEST(ParseVaryArgument, SplitsKeyAndValues) {
  const VaryKey v = ParseVaryArgument("satellites[*].camera.frame_rate_hz=5, 10,30");
  EXPECT_EQ(v.key(), "satellites[*].camera.frame_rate_hz");
  EXPECT_EQ(v.values, std::vector<std::string>({"5", "10", "30"}));
  EXPECT_THROW(ParseVaryArgument("render.optics.psf_sigma_px"), ConfigError);
  EXPECT_THROW(ParseVaryArgument("render.optics.psf_sigma_px=1,,2"), ConfigError);
  EXPECT_THROW(ParseVaryArgument("render.optics.psf_sigma_px=1,1"), ConfigError);
  EXPECT_THROW(ParseVaryArgument("=1,2"), ConfigError);
}

TEST(CampaignDefinition, CombinationsAreTheCartesianProductFirstKeySlowest) {
  CampaignDefinition d = TwoByThree();
  d.vary.push_back(ParseVaryArgument("estimate.window=ballistic,all,first:60"));
  ASSERT_EQ(d.NumCombinations(), 6);
  EXPECT_EQ(d.NumJobs(), 18);
  EXPECT_EQ(d.CombinationValues(0), std::vector<std::string>({"0.7", "ballistic"}));
  EXPECT_EQ(d.CombinationValues(2), std::vector<std::string>({"0.7", "first:60"}));
  EXPECT_EQ(d.CombinationValues(3), std::vector<std::string>({"1.0", "ballistic"}));
  EXPECT_EQ(d.CombinationLabel(5), "render.optics.psf_sigma_px=1.0, estimate.window=first:60");
}

TEST(CampaignSeed, DeterministicDistinctAndInRange) {
  std::set<std::uint64_t> seen;
  for (long long r = 0; r < 1000; ++r) {
    const std::uint64_t s = CampaignSeed(7, r);
    EXPECT_EQ(s, CampaignSeed(7, r));
    EXPECT_LT(s, std::uint64_t{1} << 62);  // the range scenario.seed accepts
    seen.insert(s);
  }
  EXPECT_EQ(seen.size(), 1000u);
  EXPECT_NE(CampaignSeed(7, 0), CampaignSeed(8, 0));
}

TEST(CampaignDefinition, JobScenarioAppliesValuesAndSeed) {
  const std::string smoke = testutil::DataPath("scenarios/smoke.yaml");
  const CampaignDefinition d = MakeCampaignDefinition(
      smoke, 2, {"satellites[*].camera.frame_rate_hz=1,2", "satellites[0].longitude_deg=4,10"}, std::nullopt);
  EXPECT_EQ(d.NumCombinations(), 4);
  EXPECT_EQ(d.seed_base, 7u);  // the file's scenario.seed
  const ScenarioFile s = d.JobScenario(1, 1);
  EXPECT_EQ(s.sim.satellites[0].camera.frame_rate_hz, 1.0);
  EXPECT_EQ(s.sim.satellites[1].camera.frame_rate_hz, 1.0);
  EXPECT_NEAR(s.sim.satellites[0].position.longitude_rad, 10.0 * M_PI / 180.0, 1e-15);
  EXPECT_EQ(s.sim.satellites[1].position.longitude_rad, 0.0);
  EXPECT_EQ(s.sim.seed, CampaignSeed(7, 1));
  EXPECT_EQ(d.JobScenario(3, 1).sim.seed, s.sim.seed);  // common random numbers
  EXPECT_NE(s.sim.file.find("(vary satellites[*].camera.frame_rate_hz=1, satellites[0].longitude_deg=10)"),
            std::string::npos)
      << s.sim.file;
}

TEST(MakeCampaignDefinition, BadKeysAndValuesAreConfigErrors) {
  const std::string smoke = testutil::DataPath("scenarios/smoke.yaml");
  std::string e = ExpectConfigError([&]() { MakeCampaignDefinition(smoke, 2, {"render.psf_sigma_px=1,2"}, {}); });
  EXPECT_NE(e.find("smoke.yaml: --vary render.psf_sigma_px: render.psf_sigma_px does not exist"), std::string::npos)
      << e;
  e = ExpectConfigError([&]() { MakeCampaignDefinition(smoke, 2, {"render.optics.psf_sigma_px=0.7,-1"}, {}); });
  EXPECT_NE(e.find("smoke.yaml (vary render.optics.psf_sigma_px=-1):"), std::string::npos) << e;
  EXPECT_NE(e.find("render.optics.psf_sigma_px"), std::string::npos) << e;
  e = ExpectConfigError([&]() { MakeCampaignDefinition(smoke, 2, {"scenario.seed=1,2"}, {}); });
  EXPECT_NE(e.find("--seed-base"), std::string::npos) << e;
  e = ExpectConfigError([&]() { MakeCampaignDefinition(smoke, 2, {"estimate.window=1,2", "estimate.window=3"}, {}); });
  EXPECT_NE(e.find("varied twice"), std::string::npos) << e;
  EXPECT_THROW(MakeCampaignDefinition(smoke, 0, {}, {}), ConfigError);
}

TEST(CampaignDefinition, YamlRoundTripAndDifferences) {
  testutil::TempDir dir;
  CampaignDefinition d = TwoByThree();
  WriteFileAtomically(dir.path() / "scenario.yaml", d.scenario_text);
  WriteFileAtomically(dir.path() / "campaign.yaml", d.Yaml());
  const CampaignDefinition back = CampaignDefinition::FromYaml(dir.path() / "campaign.yaml");
  EXPECT_EQ(back.Difference(d, "A", "B"), "");
  EXPECT_EQ(back.Yaml(), d.Yaml());
  CampaignDefinition other = d;
  other.runs = 4;
  EXPECT_EQ(d.Difference(other, "A", "B"), "--runs is 3 in A but 4 in B");
  other = d;
  other.vary[0].values.push_back("2.0");
  EXPECT_NE(d.Difference(other, "A", "B").find("--vary is render.optics.psf_sigma_px=0.7,1.0 in A"),
            std::string::npos);
  other = d;
  other.scenario_text += "b: 2\n";
  EXPECT_NE(d.Difference(other, "A", "B").find("scenario file's content differs"), std::string::npos);
  // An edited scenario copy is caught.
  WriteFileAtomically(dir.path() / "scenario.yaml", "a: 2\n");
  EXPECT_THROW(CampaignDefinition::FromYaml(dir.path() / "campaign.yaml"), InputError);
}

// A partial line of job (c, r), method m, with the given figures.
std::string PartialLine(const CampaignDefinition& d, long long c, long long r, const std::string& m, bool converged,
                        double err_km = 0, double nees = 0, bool inside = false, double crlb = 1) {
  std::vector<std::string> f = {std::to_string(c), std::to_string(r), std::to_string(CampaignSeed(d.seed_base, r)),
                                m};
  for (const std::string& v : d.CombinationValues(c)) f.push_back(v);
  auto num = [](double x) {
    std::ostringstream o;
    o << x;
    return o.str();
  };
  f.push_back(converged ? "1" : "0");
  f.push_back(converged ? "" : "no burn-out");
  const size_t rest = PartialColumns(d).size() - f.size();
  for (size_t i = 0; i < rest; ++i) f.push_back("");
  if (converged) {
    f[f.size() - rest + 0] = num(err_km);          // impact_error_km
    f[f.size() - rest + 1] = num(2 * err_km);      // cep50_km
    f[f.size() - rest + 3] = num(crlb);            // crlb_cep50_km
    f[f.size() - rest + 4] = inside ? "1" : "0";   // inside_90
    f[f.size() - rest + 5] = num(nees);            // nees
    f[f.size() - rest + 6] = num(10 * err_km);     // position_error_m
    const std::vector<std::string> columns = PartialColumns(d);
    auto at = [&](const char* name) {
      return static_cast<size_t>(std::find(columns.begin(), columns.end(), name) - columns.begin());
    };
    f[at("crlb_position_sigma_m")] = num(5 * crlb);
    f[at("truth_cd_scale")] = "1";
  }
  f[f.size() - 2] = "12.5";
  std::string line;
  for (size_t i = 0; i < f.size(); ++i) line += (i ? "," : "") + f[i];
  return line + "\n";
}

std::string Header(const CampaignDefinition& d) {
  std::string h;
  for (const std::string& c : PartialColumns(d)) h += (h.empty() ? "" : ",") + c;
  return h + "\n";
}

TEST(ParsePartialRows, KeepsCompleteJobsOnly) {
  const CampaignDefinition d = TwoByThree();
  std::string text = Header(d) + PartialLine(d, 0, 0, "subpixel", true) + PartialLine(d, 0, 0, "paper", true) +
                     PartialLine(d, 1, 2, "subpixel", false);  // job 5 lacks its paper row
  const std::string torn = PartialLine(d, 1, 2, "paper", false);
  text += torn.substr(0, torn.size() / 2);  // killed mid-write
  const JobLines jobs = ParsePartialRows(d, text, "p.csv");
  ASSERT_EQ(jobs.size(), 1u);
  ASSERT_EQ(jobs.count(0), 1u);
  EXPECT_EQ(jobs.at(0)[0], PartialLine(d, 0, 0, "subpixel", true));
  EXPECT_EQ(jobs.at(0)[1], PartialLine(d, 0, 0, "paper", true));
  // runs.csv drops the timing columns; timing.csv keeps them.
  const std::string runs = RunsCsv(d, jobs);
  EXPECT_EQ(runs.find("12.5"), std::string::npos);
  EXPECT_NE(TimingCsv(d, jobs).find(",subpixel,12.5,\n"), std::string::npos) << TimingCsv(d, jobs);
  // Another campaign's header, or a seed that is not the run's, is refused.
  EXPECT_THROW(ParsePartialRows(d, "combination,run\n", "p.csv"), InputError);
  std::string bad_seed = PartialLine(d, 0, 1, "paper", true);
  bad_seed.replace(bad_seed.find(std::to_string(CampaignSeed(11, 1))), 1, "x");
  EXPECT_THROW(ParsePartialRows(d, Header(d) + bad_seed, "p.csv"), InputError);
}

TEST(Quantile, LinearInterpolationLikeNumpy) {
  const std::vector<double> x = {3, 1, 4, 1, 5, 9, 2, 6};
  EXPECT_DOUBLE_EQ(Quantile(x, 0.5), 3.5);  // numpy.percentile(x, 50)
  EXPECT_DOUBLE_EQ(Quantile(x, 0.9), 6.9);  // numpy.percentile(x, 90)
  EXPECT_DOUBLE_EQ(Quantile({2.0}, 0.9), 2.0);
  EXPECT_TRUE(std::isnan(Quantile({}, 0.5)));
}

TEST(MeanNeesInterval, MatchesChiSquareTables) {
  // Chi-square quantiles from the standard tables (NIST/SEMATECH
  // e-Handbook 1.3.6.7.4, 3 decimals): dof 6: 1.237 and 14.449; dof 60
  // (n = 10 runs of 6 dof): 40.482 and 83.298.
  const NeesInterval one = MeanNeesInterval(1);
  EXPECT_NEAR(one.lo, 1.237, 1e-3);
  EXPECT_NEAR(one.hi, 14.449, 1e-3);
  const NeesInterval ten = MeanNeesInterval(10);
  EXPECT_NEAR(ten.lo, 40.482 / 10, 1e-4);
  EXPECT_NEAR(ten.hi, 83.298 / 10, 1e-4);
  // For many runs it tends to 6 +/- 1.96 sqrt(2 * 6 / n) (central limit).
  const NeesInterval many = MeanNeesInterval(10000);
  EXPECT_NEAR(many.lo, 6.0 - 1.96 * std::sqrt(12.0 / 10000), 2e-3);
  EXPECT_NEAR(many.hi, 6.0 + 1.96 * std::sqrt(12.0 / 10000), 2e-3);
}

TEST(Summarize, StatisticsPerCombinationAndMethod) {
  const CampaignDefinition d = TwoByThree();
  JobLines jobs;
  // Combination 0: subpixel errors 1, 2, 4 km, NEES 5, 6, 7, two inside;
  // paper: one failure, errors 3, 5.
  const double err[] = {1, 2, 4};
  for (long long r = 0; r < 3; ++r) {
    jobs[r] = {PartialLine(d, 0, r, "subpixel", true, err[r], 5.0 + static_cast<double>(r), r < 2, 2.0),
               r == 0 ? PartialLine(d, 0, r, "paper", false)
                      : PartialLine(d, 0, r, "paper", true, r == 1 ? 3.0 : 5.0, 60.0, false, 2.0)};
    jobs[3 + r] = {PartialLine(d, 1, r, "subpixel", false), PartialLine(d, 1, r, "paper", false)};
  }
  const std::vector<SummaryRow> rows = Summarize(d, RunsCsv(d, jobs));
  ASSERT_EQ(rows.size(), 4u);
  const SummaryRow& s = rows[0];
  EXPECT_EQ(s.combination, 0);
  EXPECT_EQ(s.method, "subpixel");
  EXPECT_EQ(s.values, std::vector<std::string>({"0.7"}));
  EXPECT_EQ(s.runs, 3);
  EXPECT_EQ(s.failures, 0);
  EXPECT_DOUBLE_EQ(s.median_impact_error_km, 2.0);
  EXPECT_DOUBLE_EQ(s.p90_impact_error_km, 3.6);
  EXPECT_DOUBLE_EQ(s.mean_nees, 6.0);
  EXPECT_TRUE(s.nees_consistent);
  EXPECT_NEAR(s.coverage_90, 2.0 / 3.0, 1e-15);
  EXPECT_DOUBLE_EQ(s.median_cep50_km, 4.0);
  EXPECT_DOUBLE_EQ(s.median_crlb_cep50_km, 2.0);
  EXPECT_DOUBLE_EQ(s.median_ratio_to_crlb, 1.0);
  EXPECT_NEAR(s.rms_position_error_m, std::sqrt((10.0 * 10 + 20 * 20 + 40 * 40) / 3.0), 1e-12);
  EXPECT_DOUBLE_EQ(s.median_crlb_position_sigma_m, 10.0);
  const SummaryRow& p = rows[1];
  EXPECT_EQ(p.method, "paper");
  EXPECT_EQ(p.failures, 1);
  // The failed run counts as +inf: the median of {3, 5, inf}, not of {3, 5}.
  EXPECT_DOUBLE_EQ(p.median_impact_error_km, 5.0);
  EXPECT_TRUE(std::isinf(p.p90_impact_error_km));
  EXPECT_DOUBLE_EQ(p.mean_nees, 60.0);
  EXPECT_FALSE(p.nees_consistent);
  EXPECT_DOUBLE_EQ(p.coverage_90, 0.0);
  EXPECT_EQ(rows[2].failures, 3);
  EXPECT_TRUE(std::isinf(rows[2].median_impact_error_km));
  // The CSV: NaN as an empty field, a quantile the failures reach as inf.
  const std::string csv = SummaryCsv(d, rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "combination,method,render.optics.psf_sigma_px,runs,failures,median_impact_error_km,"
            "p90_impact_error_km,mean_nees,nees_lo95,nees_hi95,nees_consistent,coverage_90,median_cep50_km,"
            "median_crlb_cep50_km,median_ratio_to_crlb,rms_position_error_m,median_crlb_position_sigma_m,"
            "median_crlb_with_pose_cep50_km,median_ratio_to_crlb_with_pose");
  EXPECT_NE(csv.find("\n1,subpixel,1.0,3,3,inf,inf,,,,,,,,inf,,,,\n"), std::string::npos) << csv;
  EXPECT_NE(SummaryTable(d, rows).find("render.optics.psf_sigma_px"), std::string::npos);
}

}  // namespace
}  // namespace irtrack::apps
