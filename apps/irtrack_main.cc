// SPDX-License-Identifier: MIT
// irtrack: the command line. Exit codes: 0 success, 1 runtime failure
// (no convergence, unreadable data), 2 bad configuration or usage.
#include <cstdio>
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/detect_command.h"
#include "core/config_reader.h"
#include "core/error.h"
#include "core/version.h"

int main(int argc, char** argv) {
  CLI::App app{"irtrack: ballistic trajectory and impact estimation from GEO staring IR cameras"};
  app.set_version_flag("--version", std::string("irtrack ") + irtrack::kVersion);
  app.require_subcommand(1);
  // --help shows every option's default (subcommands inherit this).
  app.option_defaults()->always_capture_default();
  irtrack::apps::AddSimulateCommand(app);
  irtrack::apps::AddRenderCommand(app);
  irtrack::apps::AddDetectCommands(app);
  irtrack::apps::AddEstimateCommands(app);
  irtrack::apps::AddRunCommand(app);
  irtrack::apps::AddCampaignCommands(app);
  irtrack::apps::AddReportCommand(app);
  // An unknown command is named, with the nearest one (CLI11 would only
  // say that a subcommand is required).
  if (argc > 1 && argv[1][0] != '-') {
    const std::string given = argv[1];
    std::string names, nearest;
    size_t best = 3;  // at most two edits away
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known = known || sub->get_name() == given;
      names += (names.empty() ? "" : ", ") + sub->get_name();
      const size_t d = irtrack::EditDistance(given, sub->get_name());
      if (d < best) {
        best = d;
        nearest = sub->get_name();
      }
    }
    if (!known) {
      std::cerr << "irtrack: error: unknown command '" << given << "'"
                << (nearest.empty() ? "" : "; did you mean '" + nearest + "'?") << " (commands: " << names
                << "; irtrack --help)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const irtrack::ConfigError& e) {
    std::cerr << "irtrack: error: " << e.what() << "\n";
    return 2;
  } catch (const irtrack::Error& e) {
    std::cerr << "irtrack: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "irtrack: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
