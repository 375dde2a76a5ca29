// SPDX-License-Identifier: MIT
// irtrack estimate DATASET_DIR [--model ballistic|boost] [--method subpixel|paper] [--window W]
// irtrack evaluate DATASET_DIR [--estimate FILE]
#include <filesystem>
#include <iostream>
#include <memory>

#include "apps/commands.h"
#include "apps/dataset_inputs.h"
#include "apps/estimate_exports.h"
#include "apps/scenario_file.h"
#include "core/config_reader.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "core/utc_time.h"
#include "estimate/boost_run.h"
#include "estimate/estimate_io.h"
#include "estimate/evaluation/report.h"
#include "sim/truth_io.h"

namespace irtrack::apps {

namespace fs = std::filesystem;

void AddEstimateCommands(CLI::App& app) {
  struct EstimateArgs {
    std::string dataset;
    std::string model = "ballistic";
    std::string method = "subpixel";
    std::string window;
    std::string scenario;
    std::string out;
    std::string config;
    std::string epoch_utc;
    double burnout_s = -1.0;
  };
  auto e = std::make_shared<EstimateArgs>();
  CLI::App* est = app.add_subcommand(
      "estimate", "Fit the ballistic state to a dataset's tracks and predict the impact point with its ellipse");
  est->add_option("dataset", e->dataset, "dataset directory (cameras.yaml, scenario.yaml, <camera>/tracks.csv)")
      ->required();
  est->add_option("--model", e->model,
                  "ballistic (fit the state after burn-out, default) or boost (fit a generic powered flight to the "
                  "plume: launch point, burn-out state, impact; writes estimate_boost.yaml)")
      ->check(CLI::IsMember({"ballistic", "boost"}));
  est->add_option("--method", e->method, "subpixel (irtrack) or paper (integer pixels + polynomial smoothing)")
      ->check(CLI::IsMember({"subpixel", "paper"}));
  est->add_option("--window", e->window,
                  "ballistic (to the terminal phase, default), all, first:SECONDS, or START:END seconds after burn-out");
  est->add_option("--scenario", e->scenario, "scenario YAML (default: DATASET/scenario.yaml)");
  est->add_option("--out", e->out, "output file (default: DATASET/estimate.yaml, or estimate_paper.yaml)")
      ->check(NonEmpty());
  est->add_option("--config", e->config,
                  "without a scenario.yaml (tracks from elsewhere): a YAML whose estimate: section sets the fit "
                  "(default: the defaults of docs/formats.md)");
  est->add_option("--epoch-utc", e->epoch_utc,
                  "without a scenario.yaml: the UTC time of t_s = 0, for the exports' labels")
      ->default_str("2030-01-01T00:00:00Z");
  est->add_option("--burnout-s", e->burnout_s, "burn-out time [s] instead of the detected one")
      ->default_str("")
      ->check(PositiveFinite());
  est->callback([e]() {
    const fs::path dir(e->dataset);
    if ((!e->config.empty() || !e->epoch_utc.empty()) && (!e->scenario.empty() || fs::exists(dir / "scenario.yaml"))) {
      throw ConfigError("--config and --epoch-utc are for directories without a scenario.yaml; this one has " +
                        (e->scenario.empty() ? (dir / "scenario.yaml").string() : e->scenario));
    }
    DatasetInputs in = LoadDatasetInputs(dir, e->scenario, e->burnout_s, /*tracks_required=*/true,
                                         /*scenario_required=*/false);
    if (!in.has_scenario) {
      // Real data: tracks.csv + cameras.yaml, no simulated world.
      if (!e->config.empty()) {
        const ConfigReader root = ConfigReader::FromFile(e->config);
        in.scenario.estimate = estimate::ParseEstimationConfig(root);
        if (!root.Has("estimate")) root.Fail("estimate", "is missing (the settings of the fit)");
      }
      if (in.scenario.estimate.drag == estimate::EstimationConfig::Drag::kVehicle) {
        throw ConfigError(e->config + ": estimate.drag: vehicle needs a scenario's vehicle: section; without a "
                          "scenario use ballistic_coefficient (or none)");
      }
      if (!e->epoch_utc.empty()) {
        ParseUtc(e->epoch_utc, "--epoch-utc");
        in.scenario.sim.epoch_utc = e->epoch_utc;
      }
      std::cerr << "irtrack: note: " << dir.string() << " has no scenario.yaml: estimating from cameras.yaml and "
                << "tracks.csv alone (" << (e->config.empty() ? "default estimate: settings" : e->config) << ")\n";
    }
    estimate::EstimationConfig config = in.scenario.estimate;
    if (e->model == "boost") {
      if (!e->window.empty()) throw ConfigError("--window applies to --model ballistic only");
      const estimate::BoostRunResult boost =
          estimate::RunBoostEstimation(in.tracks, in.cameras, in.burnout, config, in.scenario.sim);
      const fs::path out = e->out.empty() ? dir / "estimate_boost.yaml" : fs::path(e->out);
      WriteFileAtomically(out, estimate::BoostYaml(boost));
      WriteFileAtomically(ObservationsPathFor(out), estimate::BoostObservationsCsv(boost));
      WriteBoostExports(out, in.scenario, boost);
      std::cout << estimate::BoostSummaryText(boost);
      std::cout << "wrote " << out.string() << "\n";
      if (!boost.IsUsable()) throw RuntimeFailure("boost estimate failed: " + boost.Failure());
      return;
    }
    if (!e->window.empty()) config.window = estimate::WindowOptions::Parse(e->window, "--window");
    const estimate::EstimationResult result =
        estimate::RunEstimation(in.tracks, in.cameras, in.burnout, config, in.scenario.sim, e->method);
    const fs::path out = e->out.empty() ? dir / (e->method == "paper" ? "estimate_paper.yaml" : "estimate.yaml")
                                        : fs::path(e->out);
    WriteFileAtomically(out, estimate::EstimateYaml(result));
    WriteFileAtomically(ObservationsPathFor(out), estimate::ObservationsCsv(result));
    WriteEstimateExports(out, in.scenario, result);
    std::cout << EstimateSummaryText(result);
    std::cout << "wrote " << out.string() << "\n";
    if (!result.IsUsable()) throw RuntimeFailure("estimate failed: " + result.Failure());
  });

  struct EvaluateArgs {
    std::string dataset;
    std::string estimate;
    std::string scenario;
    std::string out;
  };
  auto v = std::make_shared<EvaluateArgs>();
  CLI::App* eval = app.add_subcommand(
      "evaluate", "Compare an estimate with the truth (errors like the paper's Table III, NEES, Cramer-Rao bound)");
  eval->add_option("dataset", v->dataset, "dataset directory")->required();
  eval->add_option("--estimate", v->estimate, "estimate file (default: DATASET/estimate.yaml)");
  eval->add_option("--scenario", v->scenario, "scenario YAML (default: DATASET/scenario.yaml)");
  eval->add_option("--out", v->out, "report file (default: DATASET/report.yaml, or report_paper.yaml)")
      ->check(NonEmpty());
  eval->callback([v]() {
    const fs::path dir(v->dataset);
    const fs::path estimate_path = v->estimate.empty() ? dir / "estimate.yaml" : fs::path(v->estimate);
    const DatasetInputs in = LoadDatasetInputs(dir, v->scenario, -1.0, /*tracks_required=*/false);
    const estimate::Report report = EvaluateStoredEstimate(in, estimate_path);
    const fs::path out = v->out.empty() ? dir / (report.method == "paper" ? "report_paper.yaml" : "report.yaml")
                                        : fs::path(v->out);
    WriteFileAtomically(out, estimate::ReportYaml(report));
    std::cout << estimate::ReportTable({report}, /*with_paper_column=*/true);
    std::cout << "wrote " << out.string() << "\n";
    if (!report.usable) throw RuntimeFailure("the estimate is not usable: " + report.failure);
  });
}

}  // namespace irtrack::apps
