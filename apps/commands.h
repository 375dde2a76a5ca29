// SPDX-License-Identifier: MIT
// The irtrack subcommands. Each Add*Command registers one subcommand on the
// CLI11 app; its callback throws irtrack::Error on bad input or failure and
// irtrack_main.cc turns that into a message and an exit code.
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <string>

namespace irtrack::apps {

// Validators of numeric options whose value, once given, must mean
// something: a finite number (NaN and inf refused; CLI11's own range checks
// let NaN through), optionally > 0 or >= 0 (issue 21: "0 means not given"
// was silently ignored).
inline CLI::Validator FiniteNumber(const char* what, double min, bool min_inclusive) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double x = 0.0;
        size_t used = 0;
        try {
          x = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || !std::isfinite(x)) return "'" + text + "' is not a finite number";
        if (min_inclusive ? x < min : x <= min) return std::string("must be ") + what + ", got " + text;
        return std::string();
      },
      what);
}
inline CLI::Validator PositiveFinite() { return FiniteNumber("> 0", 0.0, false); }
inline CLI::Validator NonNegativeFinite() { return FiniteNumber(">= 0", 0.0, true); }
inline CLI::Validator AnyFinite() { return FiniteNumber("finite", -HUGE_VAL, true); }

// An option whose value must not be empty once given (--out "").
inline CLI::Validator NonEmpty() {
  return CLI::Validator([](std::string& text) { return text.empty() ? std::string("must not be empty") : std::string(); },
                        "not empty");
}

void AddSimulateCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
// estimate and evaluate.
void AddEstimateCommands(CLI::App& app);
// The whole pipeline in one process.
void AddRunCommand(CLI::App& app);
// Monte Carlo campaigns: campaign and campaign-merge.
void AddCampaignCommands(CLI::App& app);
// The HTML report of a run or a campaign (defined in report/report_command.cc).
void AddReportCommand(CLI::App& app);

}  // namespace irtrack::apps
