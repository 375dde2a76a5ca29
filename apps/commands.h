// SPDX-License-Identifier: MIT
// The irtrack subcommands. Each Add*Command registers one subcommand on the
// CLI11 app; its callback throws irtrack::Error on bad input or failure and
// irtrack_main.cc turns that into a message and an exit code.
#pragma once

#include <CLI/CLI.hpp>

namespace irtrack::apps {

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
