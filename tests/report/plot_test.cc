// SPDX-License-Identifier: MIT
#include "report/plot.h"

#include <gtest/gtest.h>

#include <cmath>

namespace irtrack::report {
namespace {

// Width and height from the PNG's IHDR chunk (bytes 16..23, big-endian).
std::pair<int, int> PngSize(const std::string& png) {
  auto be32 = [&](size_t at) {
    return static_cast<int>(static_cast<unsigned char>(png[at]) << 24 | static_cast<unsigned char>(png[at + 1]) << 16 |
                            static_cast<unsigned char>(png[at + 2]) << 8 | static_cast<unsigned char>(png[at + 3]));
  };
  return {be32(16), be32(20)};
}

Plot LinePlot() {
  Plot p;
  p.title = "test";
  p.x_label = "time [s]";
  p.y_label = "error [m]";
  Series s;
  s.label = "a";
  for (int i = 0; i <= 10; ++i) {
    s.x.push_back(i);
    s.y.push_back(2.0 * i - 5.0);
  }
  p.series.push_back(s);
  return p;
}

TEST(PlotFrame, DataRangeWithMargin) {
  const std::optional<Frame> f = PlotFrame(LinePlot());
  ASSERT_TRUE(f);
  EXPECT_NEAR(f->x.lo, -0.4, 1e-12);  // 4 % of the span of 10
  EXPECT_NEAR(f->x.hi, 10.4, 1e-12);
  EXPECT_NEAR(f->y.lo, -5.8, 1e-12);
  EXPECT_NEAR(f->y.hi, 15.8, 1e-12);
}

TEST(PlotFrame, LogAxisIgnoresNonPositiveValues) {
  Plot p = LinePlot();
  p.log_y = true;
  p.series[0].y = {0.0, -1.0, 1.0, 10.0, 100.0, std::nan("")};
  p.series[0].x = {0, 1, 2, 3, 4, 5};
  const std::optional<Frame> f = PlotFrame(p);
  ASSERT_TRUE(f);
  EXPECT_NEAR(f->y.lo, -0.08, 1e-12);  // log10: 0..2 with 4 % margin
  EXPECT_NEAR(f->y.hi, 2.08, 1e-12);
  EXPECT_NEAR(f->x.lo, 2.0 - 0.08, 1e-12);  // only x of drawn points
}

TEST(PlotFrame, EqualAspectWidensTheShorterAxis) {
  Plot p = LinePlot();
  p.equal_aspect = true;
  p.x_range = Range{-1.0, 1.0};
  p.y_range = Range{-1.0, 1.0};
  const std::optional<Frame> f = PlotFrame(p);
  ASSERT_TRUE(f);
  // Plot area of 900 x 540 px at viewport 0.87 x 0.79: x is the longer side.
  const double aspect = 0.87 * 900 / (0.79 * 540);
  EXPECT_NEAR((f->x.hi - f->x.lo) / (f->y.hi - f->y.lo), aspect, 1e-9);
  EXPECT_NEAR(f->y.lo, -1.0, 1e-12);
  EXPECT_NEAR(f->x.lo + f->x.hi, 0.0, 1e-12);
}

TEST(PlotFrame, DegenerateAndEmpty) {
  Plot p = LinePlot();
  p.series[0].x = {3.0};
  p.series[0].y = {0.0};
  const std::optional<Frame> f = PlotFrame(p);
  ASSERT_TRUE(f);
  EXPECT_LT(f->x.lo, 3.0);
  EXPECT_GT(f->x.hi, 3.0);
  EXPECT_NEAR(f->y.lo, -1.0, 1e-12);
  p.series[0].y = {std::nan("")};
  EXPECT_FALSE(PlotFrame(p));
}

TEST(PlotFrame, CategoriesSpanHalfACategoryBeyondTheEnds) {
  Plot p = LinePlot();
  p.x_categories = {"a", "b", "c"};
  p.series[0].x = {0, 1, 2};
  p.series[0].y = {1, 2, 3};
  const std::optional<Frame> f = PlotFrame(p);
  ASSERT_TRUE(f);
  EXPECT_DOUBLE_EQ(f->x.lo, -0.5);
  EXPECT_DOUBLE_EQ(f->x.hi, 2.5);
}

TEST(SpansADecade, PositiveValuesOverAFactorOfTen) {
  Plot p = LinePlot();  // y from -5 to 15: positive 1 .. 15
  EXPECT_TRUE(SpansADecade(p));
  p.series[0].y = {2.0, 5.0, 19.0, -100.0};
  EXPECT_FALSE(SpansADecade(p));
  p.error_bars.push_back({"", {1}, {5}, {1.9}, {8}, Color::kRed});
  EXPECT_TRUE(SpansADecade(p));
  EXPECT_FALSE(SpansADecade(Plot{}));
}

TEST(RenderPng, WritesAPngOfTheRequestedSize) {
  ASSERT_TRUE(HavePngDevice());
  Plot p = LinePlot();
  p.width_px = 640;
  p.height_px = 400;
  Band b;
  b.label = "±3σ";
  b.x = {0, 5, 10};
  b.lo = {-6, -7, -8};
  b.hi = {6, 7, 8};
  p.bands.push_back(b);
  p.vertical_lines.push_back({"event", 4.0, Color::kRed, Mark::kDotted});
  p.error_bars.push_back({"bars", {1, 2}, {1, 2}, {0, 1}, {2, 3}, Color::kGreen});
  RenderStats stats;
  const std::string png = RenderPng(p, &stats);
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(PngSize(png), std::make_pair(640, 400));
  EXPECT_EQ(stats.points_drawn, 11);
  EXPECT_EQ(stats.points_left_out, 0);
}

TEST(RenderPng, LogAxisCategoriesAndEmptyPlots) {
  Plot p = LinePlot();
  p.log_y = true;  // y from -5 to 15: the non-positive ones are left out
  p.x_categories = {"4", "10", "30", "60", "a", "b", "c", "d", "e", "f", "g"};
  RenderStats stats;
  EXPECT_EQ(PngSize(RenderPng(p, &stats)), std::make_pair(900, 540));
  EXPECT_EQ(stats.points_drawn, 8);  // y = 1, 3, ..., 15
  EXPECT_EQ(stats.points_left_out, 3);
  Plot empty;
  empty.title = "nothing";
  EXPECT_EQ(PngSize(RenderPng(empty)), std::make_pair(900, 540));
}

TEST(RenderPng, ManyPlotsInARow) {
  // PLplot's global state is set up and torn down for each plot.
  for (int i = 0; i < 5; ++i) EXPECT_GT(RenderPng(LinePlot()).size(), 1000u);
}

}  // namespace
}  // namespace irtrack::report
