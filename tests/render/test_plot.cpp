// Line charts drawn on the CPU (render/plot.hpp): tick values and labels, the data-to-pixel
// mapping of the returned layout, gaps, markers, automatic ranges, error messages, and that the
// output is a function of the input alone.
//
// Pixels are predicted from PanelLayout::column/row, the transform the drawing itself uses. Line
// pixels are checked against the coverage model of the header (2 px lines, coverage 1 within
// 0.5 px of the centre line, falling linearly to 0 at 1.5 px).
//
// With LOOPSIM_PLOT_EXAMPLES=DIR the two example figures (a three-panel time history and a
// work-precision diagram) are also written to DIR/plot_example.png and DIR/plot_wp.png.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>

#include <unistd.h>

#include "render/plot.hpp"
#include "render/png_io.hpp"

namespace loopsim::render {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::array<std::uint8_t, 4> kBlue{0, 0, 255, 255};

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("loopsim_test_plot_" + std::to_string(::getpid()) + "_" + name);
}

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Pixel {
  int r, g, b, a;
};

Pixel at(const Image& image, int x, int y) {
  const std::uint8_t* p = &image.rgba[(std::size_t(y) * image.width + x) * 4];
  return {p[0], p[1], p[2], p[3]};
}

Pixel at_data(const Image& image, const PanelLayout& L, double x, double y) {
  return at(image, static_cast<int>(std::floor(L.column(x))), static_cast<int>(std::floor(L.row(y))));
}

bool is_white(const Pixel& p) { return p.r == 255 && p.g == 255 && p.b == 255 && p.a == 255; }

// Blue (0, 0, 255) blended with coverage c over white, or over the grid grey 222, leaves red and
// green at most 255 (1 − c) and blue at least 222 + 33 c.
bool mostly_blue(const Pixel& p, double coverage) {
  return p.r <= 255 * (1 - coverage) + 0.5 && p.g <= 255 * (1 - coverage) + 0.5 && p.b >= 222 + 33 * coverage - 0.5;
}

Series series(const std::string& label, std::vector<double> x, std::vector<double> y,
              std::array<std::uint8_t, 4> rgba = {}) {
  Series s;
  s.label = label;
  s.x = std::move(x);
  s.y = std::move(y);
  s.rgba = rgba;
  return s;
}

Figure one_panel(Panel p, int width = 900, int height = 0) {
  Figure f;
  f.width = width;
  f.height = height;
  f.panels.push_back(std::move(p));
  return f;
}

void expect_ticks(const std::vector<double>& got, const std::vector<double>& want, double tolerance) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], tolerance) << "tick " << i;
}

// Runs f, expecting std::invalid_argument whose message contains every one of `parts`.
template <class F>
void expect_invalid(F f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    for (const std::string& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------

TEST(NiceTicks, UnitRangeInFifths) {
  // Each tick is k · 2 / 10 rounded once: within an ulp of the decimal value.
  expect_ticks(nice_ticks(0.0, 1.0, 5), {0.0, 0.2, 0.4, 0.6, 0.8, 1.0}, 1e-15);
}

TEST(NiceTicks, MixedSignRangeUsesStepTwoAndAllTicksAreInside) {
  const std::vector<double> t = nice_ticks(-3.7, 12.1, 5);
  // Integer multiples of 2 are exact in floating point.
  expect_ticks(t, {-2, 0, 2, 4, 6, 8, 10, 12}, 0.0);
  for (double v : t) EXPECT_TRUE(v >= -3.7 && v <= 12.1) << v;
}

TEST(NiceTicks, TinyRange) {
  const std::vector<double> t = nice_ticks(1e-9, 3e-9, 5);
  // k · 5 / 1e10 rounded once: 1e-24 is about ten ulps of 1e-9.
  expect_ticks(t, {1e-9, 1.5e-9, 2e-9, 2.5e-9, 3e-9}, 1e-24);
  for (double v : t) EXPECT_TRUE(v >= 1e-9 && v <= 3e-9) << v;
}

TEST(NiceTicks, EqualBoundsAreWidenedSwappedBoundsWorkAndNonFiniteGiveNothing) {
  const std::vector<double> five = nice_ticks(5.0, 5.0, 5);  // widened to [4.5, 5.5]
  ASSERT_GE(five.size(), 3u);
  EXPECT_GE(five.front(), 4.5);
  EXPECT_LE(five.back(), 5.5);
  // 5 = 25 · 0.2, one rounding away from the decimal value.
  EXPECT_TRUE(std::any_of(five.begin(), five.end(), [](double v) { return std::abs(v - 5.0) < 1e-14; }));
  const std::vector<double> zero = nice_ticks(0.0, 0.0, 4);  // widened to [-1, 1]
  ASSERT_GE(zero.size(), 3u);
  EXPECT_GE(zero.front(), -1.0);
  EXPECT_LE(zero.back(), 1.0);
  EXPECT_TRUE(std::find(zero.begin(), zero.end(), 0.0) != zero.end());
  EXPECT_EQ(nice_ticks(1.0, 0.0, 5), nice_ticks(0.0, 1.0, 5));
  EXPECT_TRUE(nice_ticks(kNaN, 1.0, 5).empty());
  EXPECT_TRUE(nice_ticks(0.0, kInf, 5).empty());
}

TEST(LogTicks, DecadesInsideTheRange) {
  std::vector<double> want;
  for (int k = -10; k <= -2; ++k) want.push_back(std::pow(10.0, k));
  const std::vector<double> t = log_ticks(3e-11, 2e-2);
  ASSERT_EQ(t.size(), want.size());
  // pow and the exactly divided 1 / 10^k may differ in the last bit.
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i] / want[i], 1.0, 1e-15) << i;
  EXPECT_EQ(log_ticks(1.0, 1000.0), (std::vector<double>{1, 10, 100, 1000}));  // exact powers of ten
  EXPECT_TRUE(log_ticks(0.0, 10.0).empty());
  EXPECT_TRUE(log_ticks(-1.0, 10.0).empty());
  EXPECT_TRUE(log_ticks(2.0, 5.0).empty());
}

TEST(FormatTick, DecimalsFollowTheStepAndSmallOrLargeValuesUseExponents) {
  EXPECT_EQ(format_tick(0.5, 0.1), "0.5");
  EXPECT_EQ(format_tick(1.0, 0.2), "1.0");
  EXPECT_EQ(format_tick(0.30000000000000004, 0.1), "0.3");
  EXPECT_EQ(format_tick(10.0, 5.0), "10");
  EXPECT_EQ(format_tick(-2.5, 0.5), "-2.5");
  EXPECT_EQ(format_tick(0.0, 0.2), "0.0");
  EXPECT_EQ(format_tick(-1e-17, 0.2), "0.0");
  EXPECT_EQ(format_tick(0.001, 0.001), "0.001");
  EXPECT_EQ(format_tick(1e-6, 1e-6), "1e-06");
  EXPECT_EQ(format_tick(1.5e-9, 5e-10), "1.5e-09");
  EXPECT_EQ(format_tick(2e6, 1e6), "2e+06");
  EXPECT_EQ(format_tick(1234.0, 1.0), "1234");
}

TEST(Figure, ImageHasTheRequestedSizeAndAutomaticHeightGivesEachPanelThreeHundredRows) {
  Panel p;
  p.series.push_back(series("a", {0, 1}, {0, 1}));
  Figure f = one_panel(p, 640, 480);
  f.panels.push_back(p);
  const Image image = draw_figure(f);
  EXPECT_EQ(image.width, 640);
  EXPECT_EQ(image.height, 480);
  EXPECT_EQ(image.rgba.size(), 640u * 480u * 4u);

  Figure automatic = one_panel(p);
  automatic.panels.push_back(p);
  automatic.panels.push_back(p);
  const std::vector<PanelLayout> layout = layout_figure(automatic);
  ASSERT_EQ(layout.size(), 3u);
  for (const PanelLayout& L : layout) EXPECT_EQ(L.height, 300);
  const Image tall = draw_figure(automatic);
  EXPECT_EQ(tall.width, 900);
  EXPECT_GT(tall.height, 900);
  EXPECT_LT(tall.height, 1100);
  for (std::size_t i = 1; i < layout.size(); ++i) EXPECT_GE(layout[i].top, layout[i - 1].top + layout[i - 1].height);
  EXPECT_LE(layout.back().top + layout.back().height, tall.height);
}

// y = x on [0, 1] × [0, 1]: the mapped point (0.5, 0.5) is on the line, a point far from it is not.
TEST(Figure, StraightLinePassesThroughItsMappedPoints) {
  Panel p;
  p.x.min = 0.0, p.x.max = 1.0, p.y.min = 0.0, p.y.max = 1.0;
  std::vector<double> x;
  for (int i = 0; i <= 100; ++i) x.push_back(i / 100.0);
  p.series.push_back(series("y = x", x, x, kBlue));
  const Figure f = one_panel(p);
  const PanelLayout L = layout_figure(f).at(0);
  const Image image = draw_figure(f);
  EXPECT_EQ(L.x_min, 0.0);
  EXPECT_EQ(L.x_max, 1.0);
  EXPECT_DOUBLE_EQ(L.column(0.0), L.left + 0.5);  // conventions: the frame's centre column
  EXPECT_DOUBLE_EQ(L.row(1.0), L.top + 0.5);

  // The centre of the pixel holding the mapped point is within √2/2 px of the line, so its
  // coverage is at least 1.5 − √2/2 (the 0.5 is on an x grid line: the test allows for it).
  for (double v : {0.25, 0.5, 0.75}) EXPECT_TRUE(mostly_blue(at_data(image, L, v, v), 1.5 - M_SQRT1_2)) << v;
  // In every column one pixel centre is within 0.5 px of the line: full coverage, the exact colour.
  const int c = static_cast<int>(std::floor(L.column(0.5)));
  bool exact = false;
  for (int r = L.top + 1; r < L.top + L.height - 1; ++r) {
    const Pixel q = at(image, c, r);
    exact = exact || (q.r == 0 && q.g == 0 && q.b == 255);
  }
  EXPECT_TRUE(exact);
  // Far from the line and between the grid lines (x every 0.1, y every 0.2); the legend goes to
  // the empty top left corner.
  EXPECT_TRUE(is_white(at_data(image, L, 0.95, 0.05)));
  EXPECT_TRUE(is_white(at_data(image, L, 0.75, 0.3)));
  EXPECT_EQ(L.x_ticks.size(), 11u);
  EXPECT_EQ(L.y_ticks.size(), 6u);
}

TEST(Figure, LogLogSeriesWithNaNAndNegativeValueLeavesAGap) {
  Panel p;
  p.x.log = p.y.log = true;
  const std::vector<double> x{1e-3, 1e-2, 1e-1, 1, 10, 100, 1000};
  std::vector<double> y;
  for (double v : x) y.push_back(1.0 / v);
  y[3] = kNaN;  // x = 1
  y[5] = -1.0;  // x = 100
  p.series.push_back(series("1/x", x, y, kBlue));
  const Figure f = one_panel(p, 900, 600);
  PanelLayout L;
  ASSERT_NO_THROW(L = layout_figure(f).at(0));
  Image image;
  ASSERT_NO_THROW(image = draw_figure(f));
  // The shown y values 1e-3 .. 1e3 span 6 decades: whole decades, neither NaN nor -1 in the range.
  EXPECT_TRUE(L.y_log);
  EXPECT_NEAR(std::log10(L.y_min), -4.0, 1e-12);  // 4 % padding rounds out to the next decade
  EXPECT_NEAR(std::log10(L.y_max), 4.0, 1e-12);

  // Geometric means of neighbouring points map to the middle of their segment: coverage at least
  // 1.5 − √2/2 at the pixel holding it (see above).
  const auto mid = [&](std::size_t i) { return std::pair{std::sqrt(x[i] * x[i + 1]), 1.0 / std::sqrt(x[i] * x[i + 1])}; };
  for (std::size_t i : {0u, 1u}) {
    const auto [mx, my] = mid(i);
    EXPECT_TRUE(mostly_blue(at_data(image, L, mx, my), 1.5 - M_SQRT1_2)) << "segment " << i;
  }
  // Across the NaN (segments 2-3, 3-4) and the negative value (4-5, 5-6): no line. Grid greys
  // are ≥ 222 in every channel, the line has red = green = 0.
  for (std::size_t i : {2u, 3u, 4u, 5u}) {
    const auto [mx, my] = mid(i);
    const Pixel q = at_data(image, L, mx, my);
    EXPECT_GE(q.r, 222) << "gap " << i;
    EXPECT_GE(q.g, 222) << "gap " << i;
  }
  // The isolated points (x = 10 and x = 1000, between gaps) are dots of radius 1 px: coverage at
  // least 1.5 − √2/2 at the pixel holding the point, as for a line.
  EXPECT_TRUE(mostly_blue(at_data(image, L, 10.0, 0.1), 1.5 - M_SQRT1_2));
  EXPECT_TRUE(mostly_blue(at_data(image, L, 1000.0, 1e-3), 1.5 - M_SQRT1_2));
  EXPECT_TRUE(std::isnan(L.column(-1.0)));
  EXPECT_TRUE(std::isnan(L.row(0.0)));
}

TEST(Figure, MarkersWithoutALineAreFilledAndSmall) {
  Panel p;
  p.x.min = 0.0, p.x.max = 10.0, p.y.min = 0.0, p.y.max = 10.0;
  Series s = series("", {5.0}, {5.0}, kBlue);
  s.line = false;
  s.markers = true;
  p.series.push_back(s);
  const Figure f = one_panel(p, 400, 300);
  const PanelLayout L = layout_figure(f).at(0);
  const Image image = draw_figure(f);
  const int c = static_cast<int>(std::floor(L.column(5.0))), r = static_cast<int>(std::floor(L.row(5.0)));
  // A 3.5 px radius circle: fully covered within 3 px of the centre, untouched beyond 4 px.
  for (int d : {-2, 0, 2}) {
    const Pixel q = at(image, c + d, r);
    EXPECT_TRUE(q.r == 0 && q.g == 0 && q.b == 255) << d;
  }
  for (const auto& [dx, dy] : {std::pair{6, 0}, std::pair{-6, 0}, std::pair{0, 6}, std::pair{0, -6}})
    EXPECT_FALSE(at(image, c + dx, r + dy).r < 200) << dx << "," << dy;
}

TEST(Figure, AutomaticRangesPadLinearAxesAndRoundLogAxesToDecades) {
  Panel linear;
  linear.series.push_back(series("a", {0, 10}, {-2, 3}));
  const PanelLayout L = layout_figure(one_panel(linear)).at(0);
  // 4 % of the span on each side (the padding is computed in floating point: 1e-12 relative).
  EXPECT_NEAR(L.x_min, -0.4, 1e-12);
  EXPECT_NEAR(L.x_max, 10.4, 1e-12);
  EXPECT_NEAR(L.y_min, -2.2, 1e-12);
  EXPECT_NEAR(L.y_max, 3.2, 1e-12);
  for (double t : L.y_ticks) EXPECT_TRUE(t >= L.y_min && t <= L.y_max) << t;

  Panel wp;
  wp.x.log = wp.y.log = true;
  wp.series.push_back(series("m", {0.01, 0.1, 1.0}, {2e-2, 1e-5, 3e-11}));
  const PanelLayout W = layout_figure(one_panel(wp, 900, 600)).at(0);
  // Exact powers of ten when the rounded exponent is an integer: 1e-15 relative is one ulp.
  EXPECT_NEAR(W.y_min / 1e-11, 1.0, 1e-15);
  EXPECT_NEAR(W.y_max / 1e-1, 1.0, 1e-15);
  // Two decades of x: rounded to 1, 2 or 5 × 10^k instead.
  EXPECT_NEAR(W.x_min / 5e-3, 1.0, 1e-12);  // 1e-12: log10 and back
  EXPECT_NEAR(W.x_max / 2.0, 1.0, 1e-12);

  Panel narrow;
  narrow.y.log = true;
  narrow.series.push_back(series("n", {0, 1}, {2, 3}));
  const PanelLayout N = layout_figure(one_panel(narrow)).at(0);
  // Under a decade: 4 % of log10(3/2) = 0.0070 decades (1.6 %) each side, not rounded out.
  EXPECT_NEAR(N.y_min, 2.0 / std::pow(1.5, 0.04), 1e-12);  // 1e-12: log10 and back
  EXPECT_NEAR(N.y_max, 3.0 * std::pow(1.5, 0.04), 1e-12);
  EXPECT_GE(N.y_ticks.size(), 2u);

  Panel constant;
  constant.series.push_back(series("c", {0, 1, 2}, {4, 4, 4}));
  const PanelLayout C = layout_figure(one_panel(constant)).at(0);
  EXPECT_LT(C.y_min, 4.0);
  EXPECT_GT(C.y_max, 4.0);
}

TEST(Figure, NonFinitePointsDoNotAffectTheAutomaticRange) {
  Panel p;
  p.series.push_back(series("a", {0, 1, kNaN, 2, 3}, {0, 1, 1e9, kInf, 2}));
  const PanelLayout L = layout_figure(one_panel(p)).at(0);
  // Shown points: x 0, 1, 3 and y 0, 1, 2 (x = NaN and y = inf drop their whole point).
  EXPECT_NEAR(L.x_max, 3.12, 1e-12);  // 4 % padding in floating point
  EXPECT_NEAR(L.y_max, 2.08, 1e-12);
}

TEST(Figure, SharedXAxisIsTheSameInEveryPanelAndCoversAllData) {
  Figure f;
  for (int i = 0; i < 3; ++i) {
    Panel p;
    p.series.push_back(series("s", {double(i), double(i) + 5}, {0, 1}));
    f.panels.push_back(p);
  }
  f.panels.back().x.label = "time [s]";
  const std::vector<PanelLayout> layout = layout_figure(f);
  ASSERT_EQ(layout.size(), 3u);
  for (const PanelLayout& L : layout) {
    EXPECT_EQ(L.left, layout[0].left);
    EXPECT_EQ(L.width, layout[0].width);
    EXPECT_EQ(L.x_min, layout[0].x_min);
    EXPECT_EQ(L.x_max, layout[0].x_max);
    EXPECT_EQ(L.x_ticks, layout[0].x_ticks);
  }
  EXPECT_LE(layout[0].x_min, 0.0);
  EXPECT_GE(layout[0].x_max, 7.0);
}

TEST(Figure, ErrorsNameThePanelAndTheSeries) {
  expect_invalid([] { draw_figure(Figure{}); }, {"no panels"});
  Panel mismatch;
  mismatch.title = "roll";
  mismatch.series.push_back(series("front left", {0, 1, 2}, {0, 1}));
  expect_invalid([&] { draw_figure(one_panel(mismatch)); }, {"front left", "roll", "3 x values", "2 y values"});
  Panel log;
  log.y.log = true;
  log.series.push_back(series("good", {0, 1}, {kNaN, kNaN}));
  log.series.push_back(series("bad", {0, 1}, {-1, 0}));
  expect_invalid([&] { layout_figure(one_panel(log)); }, {"bad", "logarithmic", "y axis"});
  Panel limits;
  limits.x.min = 2.0, limits.x.max = 1.0;
  expect_invalid([&] { draw_figure(one_panel(limits)); }, {"x axis", "min"});
  Panel log_min;
  log_min.x.log = true;
  log_min.x.min = 0.0;
  expect_invalid([&] { draw_figure(one_panel(log_min)); }, {"logarithmic", "min"});
  expect_invalid([&] { draw_figure(one_panel(Panel{}, 900, 50)); }, {"50 px high"});
  Figure scale = one_panel(Panel{});
  scale.text_scale = 3;
  expect_invalid([&] { draw_figure(scale); }, {"text_scale"});
}

TEST(Figure, LogAxisWithOnlyNonFiniteValuesIsAnEmptyPlotNotAnError) {
  Panel p;
  p.y.log = true;
  p.series.push_back(series("none", {0, 1}, {kNaN, kNaN}));
  EXPECT_NO_THROW(draw_figure(one_panel(p)));
}

// ---------------------------------------------------------------------------------------------
// The two figures the module is for; written twice, byte for byte the same.

Figure time_history() {
  Figure f;
  f.title = "J-turn, 60 km/h";
  std::vector<double> t;
  for (int i = 0; i <= 6000; ++i) t.push_back(i * 1e-3);
  const auto response = [&](double gain, double tau, double zeta, double delay) {
    std::vector<double> v;
    for (double ti : t) {
      const double s = std::max(ti - 1.0 - delay, 0.0) / tau;
      const double wd = std::sqrt(1 - zeta * zeta);
      v.push_back(gain * (1 - std::exp(-zeta * s) * (std::cos(wd * s) + zeta / wd * std::sin(wd * s))));
    }
    return v;
  };
  const char* names[3] = {"roll angle [deg]", "yaw rate [deg/s]", "lateral acceleration [m/s^2]"};
  const char* titles[3] = {"Roll", "Yaw rate", "Lateral acceleration"};
  const double gains[3] = {3.2, 18.0, 6.1};
  for (int i = 0; i < 3; ++i) {
    Panel p;
    p.title = titles[i];
    p.y.label = names[i];
    p.series.push_back(series("loopsim", t, response(gains[i], 0.12 + 0.03 * i, 0.45, 0.0)));
    p.series.push_back(series("reference", t, response(gains[i] * 1.04, 0.13 + 0.03 * i, 0.5, 0.02)));
    f.panels.push_back(p);
  }
  f.panels.back().x.label = "time [s]";
  return f;
}

Figure work_precision() {
  Figure f;
  f.title = "Work-precision, spatial slider-crank";
  f.height = 700;
  Panel p;
  p.x.log = p.y.log = true;
  p.x.label = "CPU time [s]";
  p.y.label = "max position error [m]";
  const char* names[] = {"Euler",       "RK4",        "Dormand-Prince 5(4)", "implicit midpoint", "BDF2",
                         "Radau IIA 5", "RATTLE",     "HHT-alpha",           "generalized-alpha", "SHAKE"};
  const double orders[] = {1, 4, 5, 2, 2, 5, 2, 2, 2, 2};
  const double costs[] = {1, 4, 6, 3, 2.5, 9, 1.5, 2.2, 2.4, 1.4};
  const double consts[] = {0.3, 0.05, 0.02, 0.08, 0.2, 0.01, 0.03, 0.1, 0.06, 0.04};
  for (int m = 0; m < 10; ++m) {
    Series s;
    s.label = names[m];
    s.markers = true;
    for (int k = 0; k < 7; ++k) {
      const double h = 1e-2 / std::pow(2.0, k);
      s.x.push_back(costs[m] * 1e-3 / h * 0.01);
      s.y.push_back(consts[m] * std::pow(h * 10, orders[m]));
    }
    if (m == 0) s.y[0] = kNaN;  // a failed run: a gap
    p.series.push_back(s);
  }
  f.panels.push_back(p);
  return f;
}

TEST(Figure, ExampleFiguresAreDeterministic) {
  Figure large = time_history();
  large.text_scale = 2;
  for (const auto& [name, figure] : {std::pair{"plot_example.png", time_history()}, std::pair{"plot_wp.png", work_precision()},
                                     std::pair{"plot_example_x2.png", large}}) {
    const fs::path a = temp_file(std::string("a_") + name), b = temp_file(std::string("b_") + name);
    write_figure_png(a.string(), figure);
    write_figure_png(b.string(), figure);
    const std::string bytes = file_bytes(a);
    EXPECT_GT(bytes.size(), 1000u) << name;
    EXPECT_EQ(bytes, file_bytes(b)) << name;
    const Image back = read_png(a.string());
    const Image drawn = draw_figure(figure);
    EXPECT_EQ(back.width, drawn.width);
    EXPECT_EQ(back.rgba, drawn.rgba) << name;
    if (const char* dir = std::getenv("LOOPSIM_PLOT_EXAMPLES"))
      fs::copy_file(a, fs::path(dir) / name, fs::copy_options::overwrite_existing);
    fs::remove(a);
    fs::remove(b);
  }
}

}  // namespace
}  // namespace loopsim::render
