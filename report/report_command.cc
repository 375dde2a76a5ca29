// SPDX-License-Identifier: MIT
// irtrack report DIR [--out FILE]: the HTML report of a run or a campaign
// (report/report.h).
#include <iostream>
#include <memory>

#include "apps/commands.h"
#include "report/report.h"

namespace irtrack::apps {

void AddReportCommand(CLI::App& app) {
  struct Args {
    std::string dir;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Self-contained HTML report (plots embedded) of a run directory or a campaign directory");
  cmd->add_option("dir", args->dir, "a run directory (irtrack run --out) or a campaign directory (irtrack campaign --out)")
      ->required();
  cmd->add_option("--out", args->out, "write the page here (default DIR/report.html)");
  cmd->callback([args]() {
    const std::filesystem::path written = report::WriteReport(args->dir, args->out, report::ReportOptions{});
    std::cout << "wrote " << written.string() << "\n";
  });
}

}  // namespace irtrack::apps
