// SPDX-License-Identifier: MIT
// Plots of `irtrack report`, drawn by PLplot (Debian libplplot-dev) through
// its anti-aliased Cairo PNG device (Debian plplot-driver-cairo).
//
// A Plot is plain data (series, shaded bands, error bars, axis labels with
// their units), built and tested without PLplot; RenderPng() hands it to
// PLplot and returns the PNG file's bytes. PLplot keeps global state, so
// RenderPng() is not thread-safe: the report draws its plots one by one.
//
// Axes: linear, or base-10 logarithmic in y (points with y <= 0 are left
// out, and the count left out is returned in RenderStats). `equal_aspect`
// gives both axes the same scale (km on a map); `invert_y` puts y = min at
// the top (image rows grow downwards). Ranges are the data's, with a 4 %
// margin, unless set.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace irtrack::report {

// Colours of the palette (PLplot cmap0 indices are assigned in plot.cc).
enum class Color { kBlack, kBlue, kOrange, kGreen, kRed, kPurple, kBrown, kPink, kGray, kOlive, kCyan };

enum class Mark {
  kLine,        // solid line
  kDashed,      // dashed line
  kDotted,      // dotted line
  kPoints,      // small filled dots
  kCircles,     // open circles (a few prominent points)
  kCrosses,     // large x (a few prominent points)
  kLinePoints,  // solid line with dots at the data
};

struct Series {
  std::string label;  // legend entry; empty: none
  std::vector<double> x, y;
  Mark mark = Mark::kLine;
  Color color = Color::kBlue;
  double width = 2.0;         // line width [PLplot units, ~px]
  double symbol_scale = 1.0;  // of the point symbols
};

// A shaded area between lo(x) and hi(x), drawn under the series.
struct Band {
  std::string label;
  std::vector<double> x, lo, hi;
  Color color = Color::kBlue;
  double alpha = 0.2;
};

// Vertical error bars from lo to hi at x, with a dot at y.
struct ErrorBars {
  std::string label;
  std::vector<double> x, y, lo, hi;
  Color color = Color::kBlue;
};

// A vertical line across the whole plot at x (an event time).
struct VerticalLine {
  std::string label;
  double x = 0.0;
  Color color = Color::kGray;
  Mark mark = Mark::kDotted;  // kLine, kDashed or kDotted
};

struct Range {
  double lo = 0.0;
  double hi = 0.0;
};

// kOutsideRight narrows the plotting area to leave the right third of the
// image to the legend (for plots whose data fill the whole area).
enum class LegendPosition { kTopRight, kTopLeft, kBottomRight, kBottomLeft, kBottom, kOutsideRight, kNone };

struct Plot {
  std::string title;
  std::string x_label;  // with the unit, e.g. "time since launch [s]"
  std::string y_label;
  std::vector<Series> series;
  std::vector<Band> bands;
  std::vector<ErrorBars> error_bars;
  std::vector<VerticalLine> vertical_lines;  // not part of the data range
  bool log_y = false;
  bool equal_aspect = false;
  bool invert_y = false;
  std::optional<Range> x_range;
  std::optional<Range> y_range;
  // Category names for x = 0, 1, 2, ...: the x axis shows these instead of
  // numbers (a varied key with text values).
  std::vector<std::string> x_categories;
  LegendPosition legend = LegendPosition::kTopRight;
  int width_px = 900;
  int height_px = 540;
};

// The x and y ranges RenderPng() uses: the finite data of the series, bands
// and error bars (y > 0 only with log_y, then in log10 units) with a 4 %
// margin, a degenerate range widened to +-1 (or +-5 % of its value), the
// explicit ranges as given (log10 of y_range with log_y), and with
// equal_aspect the shorter range widened about its middle so one unit is
// the same length on both axes of the plotting area. nullopt when there is
// no finite data and no explicit range.
struct Frame {
  Range x, y;
};
std::optional<Frame> PlotFrame(const Plot& plot);

// PLplot labels a log axis at the powers of ten alone, so a log axis is
// readable only when the positive y values (series, bands, error bars)
// span at least a factor of 10.
bool SpansADecade(const Plot& plot);

struct RenderStats {
  int points_drawn = 0;      // over all series
  int points_left_out = 0;   // non-finite, or y <= 0 on a log axis
};

// Draws the plot and returns the PNG bytes. A plot without data is drawn as
// empty axes with "no data" in the title. Throws RuntimeFailure if PLplot's
// pngcairo device is not available (plplot-driver-cairo not installed).
std::string RenderPng(const Plot& plot, RenderStats* stats = nullptr);

// Whether PLplot offers the pngcairo device on this machine.
bool HavePngDevice();

}  // namespace irtrack::report
