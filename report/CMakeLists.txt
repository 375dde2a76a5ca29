# SPDX-License-Identifier: MIT
# report: `irtrack report`, the HTML report of a run or a campaign, with
# plots drawn by PLplot (Debian libplplot-dev, found through pkg-config;
# its pngcairo device comes with plplot-driver-cairo, checked at run time).
# It reads what apps/ writes (the scenario file included), so it sits above
# irtrack_apps; the irtrack executable links it for the report subcommand.
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)

irtrack_add_library(NAME irtrack_report
  SRCS base64.cc campaign_report.cc html.cc plot.cc report.cc report_command.cc run_data.cc run_report.cc
  DEPS irtrack_apps irtrack_estimate irtrack_sim irtrack_core
  PRIVATE_DEPS PkgConfig::PLPLOT)
