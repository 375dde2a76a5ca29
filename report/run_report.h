// SPDX-License-Identifier: MIT
// The report of one run: the plots of the paper's Figs. 6-10 (geodetic
// trajectory, velocity profile, the track in each camera's image, position
// and velocity error against time) for each estimate present, the ground
// near impact with the true and predicted points and the 50 % / 90 %
// ellipses, and the Table III figures, all read from the run's files.
#pragma once

#include <string>
#include <vector>

#include "report/html.h"
#include "report/plot.h"
#include "report/run_data.h"

namespace irtrack::report {

struct ReportOptions {
  // A tracked detection is compared with the true apparent position of its
  // frame when it lies within this distance of it (others belong to another
  // object, e.g. the plume or a stage) [px].
  double match_gate_px = 2.0;
  // The ground near impact is centred on the mean of the true and predicted
  // impact points; its half-width is this many times the farthest reach
  // from there of a point or of its 90 % ellipse.
  double impact_view_scale = 1.3;
  int plot_width_px = 900;
  int plot_height_px = 540;
};

struct ReportFigure {
  std::string section;  // heading the figure goes under
  std::string alt;      // what the image shows, in words
  std::string caption;
  Plot plot;
};

// Draws the figures into the page, a heading wherever the section changes
// (the run and the campaign pages both lay their figures out this way).
void AppendFigures(const std::vector<ReportFigure>& figures, HtmlPage* page);

// Every figure of a run's report, as plot data (no drawing).
std::vector<ReportFigure> RunFigures(const RunData& run, const ReportOptions& options);

// The whole page.
std::string RunReportHtml(const RunData& run, const ReportOptions& options);

}  // namespace irtrack::report
