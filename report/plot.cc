// SPDX-License-Identifier: MIT
#include "report/plot.h"

#include <plplot.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>

#include "core/error.h"
#include "core/output_dir.h"

namespace irtrack::report {
namespace {

namespace fs = std::filesystem;

// The viewport (normalised page coordinates) every plot uses: room on the
// left for the y tick labels and the y label, below for the x label, above
// for the title.
constexpr double kViewportLeft = 0.10, kViewportRight = 0.97, kViewportRightWithLegend = 0.66;
constexpr double kViewportBottom = 0.12, kViewportTop = 0.91;
constexpr double kMarginFraction = 0.04;

// cmap0 indices: 0 background, 1 axes and text, 2 grid, 3.. the palette,
// kScratch for translucent fills.
constexpr int kBackground = 0, kForeground = 1, kGrid = 2, kPaletteBase = 3, kScratch = 15;
struct Rgb {
  int r, g, b;
};
// Matplotlib's "tab10" palette (readable on white, distinguishable in
// print), black first for the truth.
constexpr Rgb kPalette[] = {{0, 0, 0},      {31, 119, 180}, {255, 127, 14}, {44, 160, 44},
                            {214, 39, 40},  {148, 103, 189}, {140, 86, 75}, {227, 119, 194},
                            {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};

int ColorIndex(Color c) { return kPaletteBase + static_cast<int>(c); }

struct Extent {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool Empty() const { return !(lo <= hi); }
};

// y as drawn: log10 on a log axis (NaN for y <= 0, which is left out).
double AxisY(const Plot& plot, double y) {
  if (!plot.log_y) return y;
  return y > 0.0 ? std::log10(y) : std::numeric_limits<double>::quiet_NaN();
}

Range Padded(const Extent& e) {
  double lo = e.lo, hi = e.hi;
  if (!(hi > lo)) {
    const double half = lo == 0.0 ? 1.0 : 0.05 * std::abs(lo);
    return {lo - half, hi + half};
  }
  const double margin = kMarginFraction * (hi - lo);
  return {lo - margin, hi + margin};
}

// Widens the shorter of x and y about its middle so one unit has the same
// length on both axes of a viewport of this physical aspect (width / height).
void EqualizeAspect(Frame* f, double viewport_aspect) {
  const double wx = f->x.hi - f->x.lo, wy = f->y.hi - f->y.lo;
  if (wx / wy < viewport_aspect) {
    const double mid = 0.5 * (f->x.lo + f->x.hi), half = 0.5 * wy * viewport_aspect;
    f->x = {mid - half, mid + half};
  } else {
    const double mid = 0.5 * (f->y.lo + f->y.hi), half = 0.5 * wx / viewport_aspect;
    f->y = {mid - half, mid + half};
  }
}

double ViewportRight(const Plot& plot) {
  return plot.legend == LegendPosition::kOutsideRight ? kViewportRightWithLegend : kViewportRight;
}

double ViewportAspect(const Plot& plot) {
  return (ViewportRight(plot) - kViewportLeft) * plot.width_px /
         ((kViewportTop - kViewportBottom) * plot.height_px);
}

// Points of a series as drawn (finite, y > 0 on a log axis).
struct Drawn {
  std::vector<PLFLT> x, y;
  int left_out = 0;
};
Drawn DrawnPoints(const Plot& plot, const std::vector<double>& x, const std::vector<double>& y) {
  Drawn d;
  const size_t n = std::min(x.size(), y.size());
  for (size_t i = 0; i < n; ++i) {
    const double ay = AxisY(plot, y[i]);
    if (std::isfinite(x[i]) && std::isfinite(ay)) {
      d.x.push_back(x[i]);
      d.y.push_back(ay);
    } else {
      ++d.left_out;
    }
  }
  return d;
}

// Runs of consecutive finite points, so a line breaks at a gap instead of
// joining across it.
std::vector<Drawn> LineRuns(const Plot& plot, const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<Drawn> runs(1);
  const size_t n = std::min(x.size(), y.size());
  for (size_t i = 0; i < n; ++i) {
    const double ay = AxisY(plot, y[i]);
    if (std::isfinite(x[i]) && std::isfinite(ay)) {
      runs.back().x.push_back(x[i]);
      runs.back().y.push_back(ay);
    } else if (!runs.back().x.empty()) {
      runs.emplace_back();
    }
  }
  return runs;
}

// Glyphs: UTF-8 text drawn at each point by plstring (the Cairo device has
// real fonts, so these are crisp).
const char* Glyph(Mark m) {
  switch (m) {
    case Mark::kPoints:
    case Mark::kLinePoints:
      return "•";
    case Mark::kCircles:
      return "○";
    case Mark::kCrosses:
      return "×";
    default:
      return "";
  }
}
bool HasLine(Mark m) { return m == Mark::kLine || m == Mark::kDashed || m == Mark::kDotted || m == Mark::kLinePoints; }
bool HasGlyph(Mark m) { return m == Mark::kPoints || m == Mark::kCircles || m == Mark::kCrosses || m == Mark::kLinePoints; }
double GlyphScale(Mark m) { return m == Mark::kPoints || m == Mark::kLinePoints ? 0.6 : 1.3; }

// PLplot's built-in line styles (pllsty): 1 solid, 2 short dashes (used as
// dots), 4 long dashes with short gaps; the legend uses the same numbers.
PLINT LineStyleNumber(Mark m) {
  if (m == Mark::kDashed) return 4;
  if (m == Mark::kDotted) return 2;
  return 1;
}
void SetLineStyle(Mark m) { pllsty(LineStyleNumber(m)); }

const std::vector<std::string>* g_categories = nullptr;  // for the label callback

void CategoryLabel(PLINT axis, PLFLT value, char* label, PLINT length, PLPointer) {
  label[0] = '\0';
  if (axis != PL_X_AXIS || g_categories == nullptr) return;
  const double r = std::round(value);
  if (std::abs(value - r) > 1e-6 || r < 0 || r >= static_cast<double>(g_categories->size())) return;
  std::snprintf(label, static_cast<size_t>(length), "%s", (*g_categories)[static_cast<size_t>(r)].c_str());
}

// PLplot ends the process (exit) on a fatal error of its own, after calling
// the handler set by plsexit: it says which plot failed and removes that
// plot's temporary PNG. Nothing of the report has been written by then (the
// page is written atomically after every plot), so the exit leaves no
// partial output; the status is non-zero.
const char* g_plot_title = nullptr;    // the plot being drawn, for the message
const char* g_temporary_png = nullptr;  // its temporary file

int OnPlplotExit(PLCHAR_VECTOR message) {
  std::fprintf(stderr, "irtrack report: PLplot failed while drawing the plot '%s': %s\n",
               g_plot_title != nullptr ? g_plot_title : "?", message != nullptr ? message : "");
  if (g_temporary_png != nullptr) std::remove(g_temporary_png);
  return 3;
}

// PLplot's state is global; an exception between plinit and plend would
// leave a stream open, so End() runs in the destructor too.
class PlplotSession {
 public:
  PlplotSession() = default;
  PlplotSession(const PlplotSession&) = delete;
  PlplotSession& operator=(const PlplotSession&) = delete;
  ~PlplotSession() { End(); }
  void Begin() { active_ = true; }
  void End() {
    if (active_) plend();
    active_ = false;
    g_categories = nullptr;
    g_plot_title = nullptr;
    g_temporary_png = nullptr;
  }

 private:
  bool active_ = false;
};

void DrawLegend(const Plot& plot) {
  std::vector<PLINT> opt, text_colors, box_colors, box_patterns, line_colors, line_styles, symbol_colors,
      symbol_numbers;
  std::vector<PLFLT> box_scales, box_widths, line_widths, symbol_scales;
  std::vector<std::string> texts, symbols;
  auto add = [&](const std::string& label, PLINT o, PLINT color, PLFLT width, const char* glyph, double scale,
                 PLINT style = 1) {
    opt.push_back(o);
    texts.push_back(label);
    text_colors.push_back(kForeground);
    box_colors.push_back(color);
    box_patterns.push_back(0);
    box_scales.push_back(0.8);
    box_widths.push_back(1.0);
    line_colors.push_back(color);
    line_styles.push_back(style);
    line_widths.push_back(width);
    symbol_colors.push_back(color);
    symbol_scales.push_back(scale);
    symbol_numbers.push_back(1);
    symbols.push_back(glyph);
  };
  for (const Band& b : plot.bands) {
    if (!b.label.empty()) add(b.label, PL_LEGEND_COLOR_BOX, ColorIndex(b.color), 1.0, "", 1.0);
  }
  for (const Series& s : plot.series) {
    if (s.label.empty()) continue;
    PLINT o = 0;
    if (HasLine(s.mark)) o |= PL_LEGEND_LINE;
    if (HasGlyph(s.mark)) o |= PL_LEGEND_SYMBOL;
    add(s.label, o, ColorIndex(s.color), s.width, Glyph(s.mark), GlyphScale(s.mark) * s.symbol_scale,
        LineStyleNumber(s.mark));
  }
  for (const VerticalLine& v : plot.vertical_lines) {
    if (!v.label.empty()) add(v.label, PL_LEGEND_LINE, ColorIndex(v.color), 1.5, "", 1.0, LineStyleNumber(v.mark));
  }
  for (const ErrorBars& e : plot.error_bars) {
    if (!e.label.empty()) add(e.label, PL_LEGEND_LINE | PL_LEGEND_SYMBOL, ColorIndex(e.color), 1.5, "•", 0.8);
  }
  if (opt.empty() || plot.legend == LegendPosition::kNone) return;
  std::vector<const char*> text_ptrs, symbol_ptrs;
  for (const std::string& t : texts) text_ptrs.push_back(t.c_str());
  for (const std::string& s : symbols) symbol_ptrs.push_back(s.c_str());
  PLINT position = PL_POSITION_INSIDE;
  switch (plot.legend) {
    case LegendPosition::kTopLeft: position |= PL_POSITION_TOP | PL_POSITION_LEFT; break;
    case LegendPosition::kBottomRight: position |= PL_POSITION_BOTTOM | PL_POSITION_RIGHT; break;
    case LegendPosition::kBottomLeft: position |= PL_POSITION_BOTTOM | PL_POSITION_LEFT; break;
    case LegendPosition::kBottom: position |= PL_POSITION_BOTTOM; break;
    case LegendPosition::kOutsideRight: position = PL_POSITION_OUTSIDE | PL_POSITION_RIGHT; break;
    default: position |= PL_POSITION_TOP | PL_POSITION_RIGHT; break;
  }
  PLFLT width = 0.0, height = 0.0;
  pllsty(1);
  const PLFLT offset = plot.legend == LegendPosition::kOutsideRight ? 0.03 : 0.01;
  pllegend(&width, &height, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, position, offset, 0.01, 0.06,
           kBackground, kForeground, 1, 0, 0, static_cast<PLINT>(opt.size()), opt.data(), 0.8, 0.75, 1.8,
           0.0, text_colors.data(), text_ptrs.data(), box_colors.data(), box_patterns.data(),
           box_scales.data(), box_widths.data(), line_colors.data(), line_styles.data(),
           line_widths.data(), symbol_colors.data(), symbol_scales.data(), symbol_numbers.data(),
           symbol_ptrs.data());
}

fs::path TemporaryPngPath() {
  static std::atomic<long long> counter{0};
  return fs::temp_directory_path() /
         ("irtrack-plot-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".png");
}

}  // namespace

std::optional<Frame> PlotFrame(const Plot& plot) {
  Extent ex, ey;
  for (const Series& s : plot.series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    for (size_t i = 0; i < n; ++i) {
      const double y = AxisY(plot, s.y[i]);
      if (std::isfinite(s.x[i]) && std::isfinite(y)) {
        ex.Add(s.x[i]);
        ey.Add(y);
      }
    }
  }
  for (const Band& b : plot.bands) {
    for (size_t i = 0; i < b.x.size() && i < b.lo.size() && i < b.hi.size(); ++i) {
      const double lo = AxisY(plot, b.lo[i]), hi = AxisY(plot, b.hi[i]);
      if (!std::isfinite(b.x[i])) continue;
      if (std::isfinite(lo) || std::isfinite(hi)) ex.Add(b.x[i]);
      ey.Add(lo);
      ey.Add(hi);
    }
  }
  for (const ErrorBars& e : plot.error_bars) {
    for (size_t i = 0; i < e.x.size() && i < e.y.size(); ++i) {
      if (!std::isfinite(e.x[i])) continue;
      ex.Add(e.x[i]);
      ey.Add(AxisY(plot, e.y[i]));
      if (i < e.lo.size()) ey.Add(AxisY(plot, e.lo[i]));
      if (i < e.hi.size()) ey.Add(AxisY(plot, e.hi[i]));
    }
  }
  if (!plot.x_categories.empty()) {
    ex.Add(-0.5);
    ex.Add(static_cast<double>(plot.x_categories.size()) - 0.5);
  }
  Frame f;
  if (plot.x_range) {
    f.x = *plot.x_range;
  } else if (!plot.x_categories.empty()) {
    f.x = {ex.lo, ex.hi};  // already half a category beyond the ends
  } else if (!ex.Empty()) {
    f.x = Padded(ex);
  } else {
    return std::nullopt;
  }
  if (plot.y_range) {
    f.y = {AxisY(plot, plot.y_range->lo), AxisY(plot, plot.y_range->hi)};
    if (!(std::isfinite(f.y.lo) && std::isfinite(f.y.hi))) {
      throw std::logic_error("PlotFrame: a log axis needs a positive y_range");
    }
  } else if (!ey.Empty()) {
    f.y = Padded(ey);
  } else {
    return std::nullopt;
  }
  if (plot.equal_aspect) EqualizeAspect(&f, ViewportAspect(plot));
  return f;
}

bool SpansADecade(const Plot& plot) {
  Extent e;
  auto add = [&](const std::vector<double>& ys) {
    for (double y : ys) {
      if (y > 0.0) e.Add(y);
    }
  };
  for (const Series& s : plot.series) add(s.y);
  for (const Band& b : plot.bands) {
    add(b.lo);
    add(b.hi);
  }
  for (const ErrorBars& b : plot.error_bars) {
    add(b.y);
    add(b.lo);
    add(b.hi);
  }
  return !e.Empty() && e.hi >= 10.0 * e.lo;
}

bool HavePngDevice() {
  // plgDevs fills at most `count` entries; PLplot 5.15 has ~40 devices.
  constexpr int kMaxDevices = 128;
  const char* menus[kMaxDevices];
  const char* names[kMaxDevices];
  const char** menu_list = menus;
  const char** name_list = names;
  int count = kMaxDevices;
  plgDevs(&menu_list, &name_list, &count);
  for (int i = 0; i < count; ++i) {
    if (std::strcmp(names[i], "pngcairo") == 0) return true;
  }
  return false;
}

std::string RenderPng(const Plot& plot, RenderStats* stats) {
  IRTRACK_CHECK(plot.width_px >= 100 && plot.height_px >= 100) << "plot size " << plot.width_px << "x" << plot.height_px;
  if (!HavePngDevice()) {
    throw RuntimeFailure("PLplot has no pngcairo device: install the Debian package plplot-driver-cairo");
  }
  RenderStats local;
  RenderStats& st = stats != nullptr ? *stats : local;
  st = RenderStats{};
  const std::optional<Frame> maybe_frame = PlotFrame(plot);
  const Frame frame = maybe_frame.value_or(Frame{{0.0, 1.0}, {0.0, 1.0}});
  const fs::path png = TemporaryPngPath();
  // Declared before the session, so it runs after the session's plend()
  // (which writes the file) on every way out.
  struct RemoveOnExit {
    fs::path path;
    ~RemoveOnExit() {
      std::error_code ec;
      fs::remove(path, ec);
    }
  } remove_png{png};

  const std::string png_name = png.string();  // before the session: it outlives plend()
  PlplotSession session;
  g_plot_title = plot.title.c_str();
  g_temporary_png = png_name.c_str();
  plsexit(&OnPlplotExit);
  plsdev("pngcairo");
  plsfnam(png.c_str());
  plspage(0.0, 0.0, plot.width_px, plot.height_px, 0, 0);
  plscmap0n(16);
  plscolbg(255, 255, 255);
  plscol0(kForeground, 0, 0, 0);
  plscol0(kGrid, 225, 225, 225);
  for (size_t i = 0; i < std::size(kPalette); ++i) {
    plscol0(kPaletteBase + static_cast<int>(i), kPalette[i].r, kPalette[i].g, kPalette[i].b);
  }
  plinit();
  session.Begin();
  pladv(0);
  plschr(0.0, 0.95);
  // Plain numbers on the axes up to 6 digits (PLplot's default switches to
  // a separate "x10^n" label at 4, which the Cairo device draws poorly).
  plsxax(6, 0);
  plsyax(6, 0);
  plvpor(kViewportLeft, ViewportRight(plot), kViewportBottom, kViewportTop);
  const double y_first = plot.invert_y ? frame.y.hi : frame.y.lo;
  const double y_second = plot.invert_y ? frame.y.lo : frame.y.hi;
  plwind(frame.x.lo, frame.x.hi, y_first, y_second);

  // Grid first, in light grey, under everything.
  const bool categorical = !plot.x_categories.empty();
  const double x_tick = categorical ? 1.0 : 0.0;
  plcol0(kGrid);
  plwidth(1.0);
  plbox(categorical ? "" : "g", x_tick, 0, plot.log_y ? "gh" : "g", 0.0, 0);

  for (const Band& b : plot.bands) {
    const int c = static_cast<int>(b.color);
    plscol0a(kScratch, kPalette[c].r, kPalette[c].g, kPalette[c].b, b.alpha);
    plcol0(kScratch);
    // One polygon per run of finite (x, lo, hi).
    std::vector<PLFLT> px, py;
    auto flush = [&](std::vector<PLFLT>& xs, std::vector<PLFLT>& los, std::vector<PLFLT>& his) {
      if (xs.size() >= 2) {
        px.assign(xs.begin(), xs.end());
        py.assign(los.begin(), los.end());
        for (size_t i = xs.size(); i-- > 0;) {
          px.push_back(xs[i]);
          py.push_back(his[i]);
        }
        plfill(static_cast<PLINT>(px.size()), px.data(), py.data());
      }
      xs.clear();
      los.clear();
      his.clear();
    };
    std::vector<PLFLT> xs, los, his;
    for (size_t i = 0; i < b.x.size() && i < b.lo.size() && i < b.hi.size(); ++i) {
      const double lo = AxisY(plot, b.lo[i]), hi = AxisY(plot, b.hi[i]);
      if (std::isfinite(b.x[i]) && std::isfinite(lo) && std::isfinite(hi)) {
        xs.push_back(b.x[i]);
        los.push_back(lo);
        his.push_back(hi);
      } else {
        flush(xs, los, his);
      }
    }
    flush(xs, los, his);
  }

  for (const Series& s : plot.series) {
    plcol0(ColorIndex(s.color));
    if (HasLine(s.mark)) {
      SetLineStyle(s.mark);
      plwidth(s.width);
      for (const Drawn& run : LineRuns(plot, s.x, s.y)) {
        if (run.x.size() >= 2) plline(static_cast<PLINT>(run.x.size()), run.x.data(), run.y.data());
      }
      pllsty(1);
    }
    const Drawn points = DrawnPoints(plot, s.x, s.y);
    st.points_drawn += static_cast<int>(points.x.size());
    st.points_left_out += points.left_out;
    if (HasGlyph(s.mark) && !points.x.empty()) {
      plschr(0.0, GlyphScale(s.mark) * s.symbol_scale);
      plstring(static_cast<PLINT>(points.x.size()), points.x.data(), points.y.data(), Glyph(s.mark));
      plschr(0.0, 0.95);
    }
  }

  for (const ErrorBars& e : plot.error_bars) {
    plcol0(ColorIndex(e.color));
    plwidth(1.5);
    std::vector<PLFLT> x, lo, hi, y;
    for (size_t i = 0; i < e.x.size() && i < e.lo.size() && i < e.hi.size(); ++i) {
      const double l = AxisY(plot, e.lo[i]), h = AxisY(plot, e.hi[i]);
      if (std::isfinite(e.x[i]) && std::isfinite(l) && std::isfinite(h)) {
        x.push_back(e.x[i]);
        lo.push_back(l);
        hi.push_back(h);
      }
    }
    if (!x.empty()) plerry(static_cast<PLINT>(x.size()), x.data(), lo.data(), hi.data());
    const Drawn centre = DrawnPoints(plot, e.x, e.y);
    if (!centre.x.empty()) {
      plschr(0.0, 0.9);
      plstring(static_cast<PLINT>(centre.x.size()), centre.x.data(), centre.y.data(), "•");
      plschr(0.0, 0.95);
    }
  }

  for (const VerticalLine& v : plot.vertical_lines) {
    if (!std::isfinite(v.x)) continue;
    plcol0(ColorIndex(v.color));
    SetLineStyle(v.mark);
    plwidth(1.5);
    PLFLT x[2] = {v.x, v.x}, y[2] = {frame.y.lo, frame.y.hi};
    plline(2, x, y);
    pllsty(1);
  }

  // Axes, ticks and labels on top.
  plcol0(kForeground);
  plwidth(1.0);
  std::string x_opt = "bcnst";
  if (categorical) {
    g_categories = &plot.x_categories;
    plslabelfunc(CategoryLabel, nullptr);
    x_opt = "bcnto";
  }
  plbox(x_opt.c_str(), x_tick, 0, plot.log_y ? "bcnstlv" : "bcnstv", 0.0, 0);
  if (categorical) plslabelfunc(nullptr, nullptr);
  plschr(0.0, 1.0);
  plmtex("b", 3.0, 0.5, 0.5, plot.x_label.c_str());
  plmtex("l", 5.0, 0.5, 0.5, plot.y_label.c_str());
  plschr(0.0, 1.15);
  const std::string title = maybe_frame ? plot.title : plot.title + " (no data)";
  plmtex("t", 1.2, 0.5, 0.5, title.c_str());
  plschr(0.0, 0.95);
  DrawLegend(plot);
  session.End();

  const std::string bytes = ReadFile(png);
  if (bytes.size() < 8 || bytes.compare(1, 3, "PNG") != 0) {
    throw RuntimeFailure("PLplot wrote no PNG for the plot '" + plot.title + "'");
  }
  return bytes;
}

}  // namespace irtrack::report
