// The figure is planned first (ranges, ticks, labels and every box, plan_figure), then drawn
// (draw_plan): layout_figure returns the planned panel boxes, draw_figure the picture of the same
// plan, so tests map data to pixels with exactly the transform the drawing used.
//
// Lines and markers of one series are accumulated as a coverage mask over the plot area (the
// maximum over segments and markers, i.e. the coverage of their union) and blended once, so joints
// and overlapping markers are not darkened and a translucent colour stays even.
#include "render/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "render/overlay.hpp"
#include "render/png_io.hpp"

namespace loopsim::render {

namespace {

using Rgba = std::array<std::uint8_t, 4>;

// Eight categorical colours, distinguishable on white and from each other.
constexpr Rgba kPalette[8] = {{31, 119, 180, 255}, {255, 127, 14, 255}, {44, 160, 44, 255},   {214, 39, 40, 255},
                              {148, 103, 189, 255}, {140, 86, 75, 255}, {227, 119, 194, 255}, {23, 190, 207, 255}};
constexpr Rgba kFrame{0, 0, 0, 255}, kText{20, 20, 20, 255}, kTickText{60, 60, 60, 255}, kGrid{222, 222, 222, 255},
    kMinorGrid{241, 241, 241, 255}, kLegendFill{255, 255, 255, 255}, kLegendFrame{170, 170, 170, 255};

constexpr double kHalfWidth = 1.0;  // px: 2 px lines
constexpr int kMargin = 12;         // px around the figure
constexpr int kTick = 4, kMinorTick = 2, kTickGap = 3, kPanelGap = 14, kHeaderGap = 8;
constexpr int kAutoPlotHeight = 300;
constexpr int kMinPlotSize = 40;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// 10^k, exact for 0 <= k <= 22 and correctly rounded for -22 <= k < 0.
double pow10i(int k) {
  if (k >= 0 && k <= 22) {
    double r = 1.0;
    for (int i = 0; i < k; ++i) r *= 10.0;
    return r;
  }
  if (k < 0 && k >= -22) return 1.0 / pow10i(-k);
  return std::pow(10.0, k);
}

// m · 10^k rounded once.
double scaled(double m, int k) { return k >= 0 ? m * pow10i(k) : m / pow10i(-k); }

// ---------------------------------------------------------------------------------------------
// Tick labels.

// The fewest decimals (0..15) that write `step` exactly (to 1e-6 relative).
int decimals_for(double step) {
  step = std::abs(step);
  if (!std::isfinite(step) || step == 0) return 0;
  for (int d = 0; d <= 15; ++d) {
    const double s = scaled(step, d);
    if (std::abs(s - std::round(s)) <= 1e-6 * std::max(1.0, s)) return d;
  }
  return 15;
}

bool wants_exponent(double v) {
  const double a = std::abs(v);
  return v != 0 && (a >= 1e6 || a < 1e-4);
}

double usable_step(double v, double step) {
  if (std::isfinite(step) && step > 0) return step;
  return v != 0 && std::isfinite(v) ? std::abs(v) : 1.0;
}

std::string printf_string(const char* format, int decimals, double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, decimals, v);
  return buffer;
}

std::string fixed_label(double v, double step) {
  const int d = decimals_for(step);
  if (std::abs(v) < 0.5 * scaled(1.0, -d)) v = 0.0;  // no "-0.0"
  return printf_string("%.*f", d, v);
}

std::string exponent_label(double v, double step) {
  if (v == 0) return "0";
  const int e = static_cast<int>(std::floor(std::log10(std::abs(v))));
  const int d = std::min(decimals_for(step / scaled(1.0, e)), 15);
  std::string s = printf_string("%.*e", d, v);
  const std::size_t at = s.find('e');
  std::string mantissa = s.substr(0, at);
  if (mantissa.find('.') != std::string::npos) {
    while (!mantissa.empty() && mantissa.back() == '0') mantissa.pop_back();
    if (!mantissa.empty() && mantissa.back() == '.') mantissa.pop_back();
  }
  return mantissa + s.substr(at);
}

// |v| below 1e-9 step is zero.
double snap_zero(double v, double step) { return std::abs(v) < 1e-9 * usable_step(v, step) ? 0.0 : v; }

std::string label_for(double v, double step, bool exponent) {
  if (!std::isfinite(v)) return printf_string("%.*g", 6, v);
  step = usable_step(v, step);
  v = snap_zero(v, step);
  return exponent ? exponent_label(v, step) : fixed_label(v, step);
}

// Labels of one axis: all in exponent form when any needs it. steps[i] is the step of tick i.
std::vector<std::string> axis_labels(const std::vector<double>& ticks, const std::vector<double>& steps) {
  bool exponent = false;
  for (std::size_t i = 0; i < ticks.size(); ++i)
    exponent = exponent || wants_exponent(snap_zero(ticks[i], steps[i]));
  std::vector<std::string> labels;
  for (std::size_t i = 0; i < ticks.size(); ++i) labels.push_back(label_for(ticks[i], steps[i], exponent));
  return labels;
}

// ---------------------------------------------------------------------------------------------
// Tick values.

std::vector<double> nice_ticks_with_step(double lo, double hi, int target_count, double* step_out) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {};
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo <= 1e-12 * std::max(std::abs(lo), std::abs(hi))) {
    const double mid = 0.5 * (lo + hi), d = mid == 0 ? 1.0 : 0.1 * std::abs(mid);
    lo = mid - d;
    hi = mid + d;
  }
  if (!std::isfinite(hi - lo)) return {};
  target_count = std::clamp(target_count, 1, 1000);
  const double raw = (hi - lo) / target_count;
  int e = static_cast<int>(std::floor(std::log10(raw)));
  const double norm = raw / scaled(1.0, e);
  // The 1-2-5 step nearest to raw on a log scale (thresholds at the geometric means).
  int m = norm < std::sqrt(2.0) ? 1 : norm < std::sqrt(10.0) ? 2 : norm < std::sqrt(50.0) ? 5 : 10;
  if (m == 10) {
    m = 1;
    ++e;
  }
  const double step = scaled(m, e);
  if (step_out) *step_out = step;
  const double eps = 1e-9 * step;
  const auto k0 = static_cast<long long>(std::floor(lo / step)), k1 = static_cast<long long>(std::ceil(hi / step));
  std::vector<double> ticks;
  for (long long k = k0; k <= k1; ++k) {
    double v = scaled(static_cast<double>(k) * m, e);
    if (v < lo - eps || v > hi + eps) continue;
    v = std::clamp(v, lo, hi);
    if (std::abs(v) < eps) v = 0.0;
    if (ticks.empty() || v > ticks.back()) ticks.push_back(v);
  }
  return ticks;
}

// ---------------------------------------------------------------------------------------------
// Ranges.

bool shown(double v, bool log) { return std::isfinite(v) && (!log || v > 0); }

struct Extent {
  double lo = kInf, hi = -kInf;
  bool empty() const { return lo > hi; }
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
};

std::string panel_name(std::size_t i, const Panel& p) {
  return "panel " + std::to_string(i) + (p.title.empty() ? "" : " '" + p.title + "'");
}

std::string series_name(std::size_t i, const Series& s) {
  return s.label.empty() ? "series " + std::to_string(i) + " (unlabelled)" : "series '" + s.label + "'";
}

void check_limits(const Axis& a, const std::string& what) {
  for (const auto& [name, v] : {std::pair{"min", a.min}, std::pair{"max", a.max}}) {
    if (!v) continue;
    if (!std::isfinite(*v)) throw std::invalid_argument("plot: " + what + " " + name + " is not finite");
    if (a.log && *v <= 0)
      throw std::invalid_argument("plot: " + what + " is logarithmic but its " + name + " " + label_for(*v, 0, true) +
                                  " is not > 0");
  }
  if (a.min && a.max && !(*a.min < *a.max))
    throw std::invalid_argument("plot: " + what + " min " + label_for(*a.min, 0, true) + " is not below its max " +
                                label_for(*a.max, 0, true));
}

// A log axis needs a finite value > 0; `values` picks the coordinate (x or y) of a series.
template <class Values>
void check_log_has_positive(const Figure& f, const std::vector<std::size_t>& panels, Values values,
                            const std::string& what) {
  bool any_positive = false, any_finite = false;
  std::string offenders;
  for (std::size_t pi : panels) {
    const Panel& p = f.panels[pi];
    for (std::size_t si = 0; si < p.series.size(); ++si) {
      bool finite = false, positive = false;
      for (double v : values(p.series[si])) {
        finite = finite || std::isfinite(v);
        positive = positive || (std::isfinite(v) && v > 0);
      }
      any_finite = any_finite || finite;
      any_positive = any_positive || positive;
      if (finite && !positive)
        offenders += (offenders.empty() ? "" : ", ") + (panels.size() > 1 ? panel_name(pi, p) + " " : "") +
                     series_name(si, p.series[si]);
    }
  }
  if (any_finite && !any_positive)
    throw std::invalid_argument("plot: the " + what + " is logarithmic but has no value > 0 to show (" + offenders +
                                ": only values <= 0)");
}

// The largest (down) or smallest (up) 1, 2 or 5 × 10^k on that side of 10^u; returned in log10.
double snap125(double u, bool up) {
  const int k = static_cast<int>(std::floor(u));
  const double mantissa = std::pow(10.0, u - k);
  static constexpr double kSteps[] = {1, 2, 5, 10};
  if (up) {
    for (double m : kSteps)
      if (m >= mantissa * (1 - 1e-12)) return std::log10(scaled(m, k));
  } else {
    for (int i = 3; i >= 0; --i)
      if (kSteps[i] <= mantissa * (1 + 1e-12)) return std::log10(scaled(kSteps[i], k));
  }
  return u;
}

// The axis range in data units from the shown values and the explicit limits (conventions in the
// header). Works in axis units: the value, or its log10.
std::pair<double, double> axis_range(const Extent& e, const Axis& a, const std::string& what) {
  const auto to = [&](double v) { return a.log ? std::log10(v) : v; };
  double lo = e.empty() ? 0.0 : to(e.lo), hi = e.empty() ? 1.0 : to(e.hi);
  if (a.min) lo = to(*a.min);
  if (a.max) hi = to(*a.max);
  if (!(a.min && a.max)) {
    if (hi - lo <= 1e-12 * std::max(std::abs(lo), std::abs(hi))) {
      const double mid = a.min ? lo : a.max ? hi : 0.5 * (lo + hi);
      const double d = a.log ? 0.5 : mid == 0 ? 1.0 : 0.1 * std::abs(mid);
      lo = a.min ? lo : a.max ? mid - 2 * d : mid - d;
      hi = a.max ? hi : a.min ? mid + 2 * d : mid + d;
    }
    const double pad = 0.04 * (hi - lo);
    if (!a.min) lo -= pad;
    if (!a.max) hi += pad;
    if (a.log && hi - lo >= 1.0) {  // under a decade the padded range stays as it is
      const bool decades = hi - lo >= 3.0;
      if (!a.min) lo = decades ? std::floor(lo) : snap125(lo, false);
      if (!a.max) hi = decades ? std::ceil(hi) : snap125(hi, true);
    }
  }
  const auto from = [&](double u, const std::optional<double>& given) {
    if (given) return *given;
    if (!a.log) return u;
    const double r = std::round(u);
    return std::abs(u - r) < 1e-9 ? scaled(1.0, static_cast<int>(r)) : std::pow(10.0, u);
  };
  const double min = from(lo, a.min), max = from(hi, a.max);
  if (!std::isfinite(min) || !std::isfinite(max) || !(min < max) || !std::isfinite(max - min))
    throw std::invalid_argument("plot: the values of the " + what + " are too large to plot");
  return {min, max};
}

// ---------------------------------------------------------------------------------------------
// Plan.

struct AxisPlan {
  bool log = false;
  double min = 0, max = 1;
  std::vector<double> ticks;        // labelled, with grid lines
  std::vector<std::string> labels;
  std::vector<double> minor;        // grid lines and short ticks without labels
};

int widest(const std::vector<std::string>& labels, int scale) {
  int w = 0;
  for (const std::string& l : labels) w = std::max(w, text_size(l, scale).width);
  return w;
}

// Ticks for an axis `pixels` long. Labels along x need their width plus a gap between centres,
// along y their height plus a gap.
AxisPlan plan_axis(bool log, double min, double max, double pixels, bool along_x, int scale) {
  AxisPlan a;
  a.log = log;
  a.min = min;
  a.max = max;
  const auto spacing_ok = [&](const std::vector<std::string>& labels, double px) {
    const double need = along_x ? widest(labels, scale) + 14.0 * scale : 8.0 * scale + 10.0;
    return px >= need;
  };
  const auto linear = [&](int start) {
    for (int target = start;; --target) {
      double step = 1;
      std::vector<double> ticks = nice_ticks_with_step(min, max, target, &step);
      std::vector<std::string> labels = axis_labels(ticks, std::vector<double>(ticks.size(), step));
      if (target <= 2 || spacing_ok(labels, pixels * step / (max - min))) {
        a.ticks = std::move(ticks);
        a.labels = std::move(labels);
        return;
      }
    }
  };
  if (!log) {
    linear(std::clamp(static_cast<int>(pixels / ((along_x ? 80.0 : 40.0) * scale)), 3, 12));
    return a;
  }
  const double l0 = std::log10(min), l1 = std::log10(max), per_decade = pixels / (l1 - l0);
  const std::vector<double> decades = log_ticks(min, max);
  const auto exponent = [](double v) { return static_cast<int>(std::lround(std::log10(v))); };
  if (decades.size() >= 2) {
    const std::vector<std::string> all = axis_labels(decades, decades);
    int stride = 1;
    for (int s : {1, 2, 3, 4, 5, 10, 20, 25, 50, 100}) {
      stride = s;
      if (spacing_ok(all, per_decade * s)) break;
    }
    // Multiples of the stride (1e-10, 1e-8, ...), or every stride-th from the first when that
    // would leave fewer than two.
    int kept = 0;
    for (double v : decades) kept += exponent(v) % stride == 0;
    const bool aligned = kept >= 2;
    for (std::size_t i = 0; i < decades.size(); ++i) {
      const int k = exponent(decades[i]);
      const bool keep = aligned ? k % stride == 0 : static_cast<int>(i) % stride == 0;
      if (keep) {
        a.ticks.push_back(decades[i]);
        a.labels.push_back(all[i]);
      } else {
        a.minor.push_back(decades[i]);
      }
    }
    if (stride == 1 && per_decade >= 40.0) {
      for (int k = exponent(decades.front()) - 1; k <= exponent(decades.back()); ++k)
        for (int m = 2; m <= 9; ++m) {
          const double v = scaled(m, k);
          if (v > min && v < max) a.minor.push_back(v);
        }
    }
    std::sort(a.minor.begin(), a.minor.end());
    return a;
  }
  // Less than two decades inside: 1, 2 and 5 × 10^k, else linear ticks of the values.
  std::vector<double> ticks;
  for (int k = static_cast<int>(std::floor(l0)); k <= static_cast<int>(std::ceil(l1)); ++k)
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = scaled(m, k);
      if (v >= min * (1 - 1e-12) && v <= max * (1 + 1e-12)) ticks.push_back(std::clamp(v, min, max));
    }
  std::vector<std::string> labels = axis_labels(ticks, ticks);
  bool ok = ticks.size() >= 2;
  for (std::size_t i = 1; ok && i < ticks.size(); ++i)
    ok = spacing_ok(labels, pixels * (std::log10(ticks[i]) - std::log10(ticks[i - 1])) / (l1 - l0));
  if (ok) {
    a.ticks = std::move(ticks);
    a.labels = std::move(labels);
  } else {
    linear(std::clamp(static_cast<int>(pixels / ((along_x ? 80.0 : 40.0) * scale)), 3, 6));
  }
  if (per_decade >= 40.0)
    for (int k = static_cast<int>(std::floor(l0)); k <= static_cast<int>(std::ceil(l1)); ++k)
      for (int m = 1; m <= 9; ++m) {
        const double v = scaled(m, k);
        if (v > min && v < max && std::find(a.ticks.begin(), a.ticks.end(), v) == a.ticks.end()) a.minor.push_back(v);
      }
  return a;
}

struct PanelPlan {
  PanelLayout layout;
  AxisPlan x, y;
  bool x_labels = true;  // tick labels and the x label under this panel
  std::string x_label;
  int title_y = -1, y_label_y = -1;  // text tops; -1: none
  bool title_beside_y_label = false;
};

struct Plan {
  int width = 0, height = 0, scale = 1;
  int title_y = -1;
  std::vector<PanelPlan> panels;
};

Plan plan_figure(const Figure& f) {
  if (f.panels.empty()) throw std::invalid_argument("plot: the figure has no panels");
  if (f.text_scale != 1 && f.text_scale != 2)
    throw std::invalid_argument("plot: text_scale is " + std::to_string(f.text_scale) + ", not 1 or 2");
  if (f.width <= 0 || f.height < 0)
    throw std::invalid_argument("plot: the figure size " + std::to_string(f.width) + " x " + std::to_string(f.height) +
                                " is not positive (height 0 for automatic)");
  const std::size_t n = f.panels.size();
  for (std::size_t pi = 0; pi < n; ++pi) {
    const Panel& p = f.panels[pi];
    for (std::size_t si = 0; si < p.series.size(); ++si) {
      const Series& s = p.series[si];
      if (s.x.size() != s.y.size())
        throw std::invalid_argument("plot: " + panel_name(pi, p) + " " + series_name(si, s) + " has " +
                                    std::to_string(s.x.size()) + " x values but " + std::to_string(s.y.size()) +
                                    " y values");
    }
  }

  Plan plan;
  plan.width = f.width;
  plan.scale = f.text_scale;
  plan.panels.resize(n);
  const int s = f.text_scale, text_h = kGlyphHeight * s;

  // Ranges: x first (shared or per panel), then y over the points inside the x range.
  const auto x_of = [](const Series& se) -> const std::vector<double>& { return se.x; };
  const auto y_of = [](const Series& se) -> const std::vector<double>& { return se.y; };
  const auto x_extent = [&](std::size_t pi, bool x_log) {
    Extent e;
    const Panel& p = f.panels[pi];
    for (const Series& se : p.series)
      for (std::size_t i = 0; i < se.x.size(); ++i)
        if (shown(se.x[i], x_log) && shown(se.y[i], p.y.log)) e.add(se.x[i]);
    return e;
  };
  if (f.shared_x) {
    const Axis& xa = f.panels.back().x;
    const std::string what = "shared x axis (of the bottom " + panel_name(n - 1, f.panels.back()) + ")";
    check_limits(xa, what);
    std::vector<std::size_t> all(n);
    for (std::size_t i = 0; i < n; ++i) all[i] = i;
    if (xa.log) check_log_has_positive(f, all, x_of, what);
    Extent e;
    for (std::size_t pi = 0; pi < n; ++pi) {
      const Extent pe = x_extent(pi, xa.log);
      if (!pe.empty()) e.add(pe.lo), e.add(pe.hi);
    }
    const auto [lo, hi] = axis_range(e, xa, what);
    for (std::size_t pi = 0; pi < n; ++pi) {
      plan.panels[pi].x = AxisPlan{xa.log, lo, hi, {}, {}, {}};
      plan.panels[pi].x_labels = pi + 1 == n;
      plan.panels[pi].x_label = pi + 1 == n ? xa.label : "";
    }
  } else {
    for (std::size_t pi = 0; pi < n; ++pi) {
      const Axis& xa = f.panels[pi].x;
      const std::string what = "x axis of " + panel_name(pi, f.panels[pi]);
      check_limits(xa, what);
      if (xa.log) check_log_has_positive(f, {pi}, x_of, what);
      const auto [lo, hi] = axis_range(x_extent(pi, xa.log), xa, what);
      plan.panels[pi].x = AxisPlan{xa.log, lo, hi, {}, {}, {}};
      plan.panels[pi].x_label = xa.label;
    }
  }
  for (std::size_t pi = 0; pi < n; ++pi) {
    const Panel& p = f.panels[pi];
    PanelPlan& pp = plan.panels[pi];
    const std::string what = "y axis of " + panel_name(pi, p);
    check_limits(p.y, what);
    if (p.y.log) check_log_has_positive(f, {pi}, y_of, what);
    Extent e;
    for (const Series& se : p.series)
      for (std::size_t i = 0; i < se.x.size(); ++i)
        if (shown(se.x[i], pp.x.log) && shown(se.y[i], p.y.log) && se.x[i] >= pp.x.min && se.x[i] <= pp.x.max)
          e.add(se.y[i]);
    const auto [lo, hi] = axis_range(e, p.y, what);
    pp.y = AxisPlan{p.y.log, lo, hi, {}, {}, {}};
  }

  // Rows, top to bottom; run once with no plot height to find the fixed part.
  const auto rows = [&](int plot_h) {
    int y = kMargin;
    plan.title_y = -1;
    if (!f.title.empty()) {
      plan.title_y = y;
      y += text_size(f.title, 2 * s).height + 10;
    }
    for (std::size_t pi = 0; pi < n; ++pi) {
      const Panel& p = f.panels[pi];
      PanelPlan& pp = plan.panels[pi];
      const bool title = !p.title.empty(), y_label = !p.y.label.empty();
      // Title centred over the plot, y label at the left: one row when they clear each other
      // (estimated with a 50 px left margin; draw_plan moves the title right of the label).
      const int tw = text_size(p.title, s).width + 1, yw = text_size(p.y.label, s).width;
      pp.title_beside_y_label = title && y_label && kMargin + yw + 16 <= (f.width + 50 - kMargin) / 2 - tw / 2;
      pp.title_y = pp.y_label_y = -1;
      if (title && y_label && !pp.title_beside_y_label) {
        pp.title_y = y;
        pp.y_label_y = y + text_h + 4;
        y += 2 * text_h + 4 + kHeaderGap;
      } else if (title || y_label) {
        pp.title_y = title ? y : -1;
        pp.y_label_y = y_label ? y : -1;
        y += text_h + kHeaderGap;
      } else {
        y += 4 * s;  // room for the top tick label
      }
      pp.layout.top = y;
      pp.layout.height = plot_h;
      y += plot_h;
      if (pp.x_labels) y += kTick + kTickGap + text_h;
      if (!pp.x_label.empty()) y += 6 + text_h;
      y += pi + 1 < n ? kPanelGap : 4 * s;
    }
    return y + kMargin;
  };
  const int fixed = rows(0);
  const int plot_h = f.height == 0 ? kAutoPlotHeight : (f.height - fixed) / static_cast<int>(n);
  if (plot_h < kMinPlotSize)
    throw std::invalid_argument("plot: a figure " + std::to_string(f.height) + " px high leaves " +
                                std::to_string(plot_h) + " px per panel for " + std::to_string(n) +
                                " panels (at least " + std::to_string(fixed + kMinPlotSize * int(n)) + " px needed)");
  const int total = rows(plot_h);
  plan.height = f.height == 0 ? total : f.height;

  // y ticks, then the common left margin, then x ticks.
  int label_w = 0;
  for (PanelPlan& pp : plan.panels) {
    pp.y = plan_axis(pp.y.log, pp.y.min, pp.y.max, plot_h - 1, false, s);
    label_w = std::max(label_w, widest(pp.y.labels, s));
  }
  const int left = kMargin + label_w + kTickGap + kTick;
  const int right = kMargin + 3 * kGlyphAdvance * s;
  const int plot_w = f.width - left - right;
  if (plot_w < kMinPlotSize)
    throw std::invalid_argument("plot: a figure " + std::to_string(f.width) + " px wide leaves " +
                                std::to_string(plot_w) + " px for the plot area (at least " +
                                std::to_string(left + right + kMinPlotSize) + " px needed)");
  for (std::size_t pi = 0; pi < n; ++pi) {
    PanelPlan& pp = plan.panels[pi];
    if (!f.shared_x || pi == 0)
      pp.x = plan_axis(pp.x.log, pp.x.min, pp.x.max, plot_w - 1, true, s);
    else
      pp.x = plan.panels[0].x;
    PanelLayout& L = pp.layout;
    L.left = left;
    L.width = plot_w;
    L.x_min = pp.x.min;
    L.x_max = pp.x.max;
    L.y_min = pp.y.min;
    L.y_max = pp.y.max;
    L.x_log = pp.x.log;
    L.y_log = pp.y.log;
    L.x_ticks = pp.x.ticks;
    L.y_ticks = pp.y.ticks;
  }
  return plan;
}

// ---------------------------------------------------------------------------------------------
// Raster.

enum class Shape { Circle, Square, Diamond, Triangle };

// Signed distance (px, negative inside) from a marker's centre offset (dx, dy), y down.
double marker_distance(Shape shape, double dx, double dy) {
  switch (shape) {
    case Shape::Circle: return std::hypot(dx, dy) - 3.5;
    case Shape::Square: return std::max(std::abs(dx), std::abs(dy)) - 3.0;
    case Shape::Diamond: return (std::abs(dx) + std::abs(dy) - 4.2) / std::sqrt(2.0);
    case Shape::Triangle: {  // apex up, circumradius 5: edges at the inradius 2.5
      const double c = std::sqrt(3.0) / 2.0;
      return std::max({dy, c * dx - 0.5 * dy, -c * dx - 0.5 * dy}) - 2.5;
    }
  }
  return 0;
}

// A coverage mask (0..1 per pixel) over a rectangle of the image.
class Coverage {
 public:
  Coverage(int x, int y, int w, int h)
      : x_(x), y_(y), w_(std::max(w, 0)), h_(std::max(h, 0)), c_(std::size_t(w_) * h_, 0.0f) {}

  // A line of half width hw from a to b (a dot when a == b), round-capped.
  void segment(double ax, double ay, double bx, double by, double hw) {
    const double m = hw + 2.0;
    const double xmin = x_ - m, xmax = x_ + w_ + m, ymin = y_ - m, ymax = y_ + h_ + m;
    const double dx = bx - ax, dy = by - ay;
    if (!std::isfinite(dx) || !std::isfinite(dy)) return;
    // Liang–Barsky, remembering which boundary (0 none, 1 vertical, 2 horizontal) set each end.
    double t0 = 0, t1 = 1, bound0 = 0, bound1 = 0;
    int side0 = 0, side1 = 0;
    const auto clip = [&](double p, double q, int side, double bound) {  // keep p·t <= q
      if (p == 0) return q >= 0;
      const double t = q / p;
      if (p < 0) {
        if (t > t1) return false;
        if (t > t0) t0 = t, side0 = side, bound0 = bound;
      } else {
        if (t < t0) return false;
        if (t < t1) t1 = t, side1 = side, bound1 = bound;
      }
      return true;
    };
    if (!clip(-dx, ax - xmin, 1, xmin) || !clip(dx, xmax - ax, 1, xmax) || !clip(-dy, ay - ymin, 2, ymin) ||
        !clip(dy, ymax - ay, 2, ymax))
      return;
    // A clipped end lies on its boundary exactly; its other coordinate comes from the endpoint
    // nearer to it along the line, which stays accurate when the far endpoint is huge (a series
    // running off a fixed axis range).
    const auto end = [&](double t, int side, double bound) -> std::pair<double, double> {
      const double px = t < 0.5 ? ax : bx, py = t < 0.5 ? ay : by;
      if (side == 1) return {bound, py + (bound - px) * (dy / dx)};
      if (side == 2) return {px + (bound - py) * (dx / dy), bound};
      return {px, py};
    };
    auto [cx0, cy0] = end(t0, side0, bound0);
    auto [cx1, cy1] = end(t1, side1, bound1);
    cx0 = std::clamp(cx0, xmin, xmax), cy0 = std::clamp(cy0, ymin, ymax);
    cx1 = std::clamp(cx1, xmin, xmax), cy1 = std::clamp(cy1, ymin, ymax);
    // Short pieces keep each bounding box small for long diagonal segments.
    const int pieces = std::max(1, static_cast<int>(std::ceil(std::hypot(cx1 - cx0, cy1 - cy0) / 8.0)));
    for (int k = 0; k < pieces; ++k) {
      const double u0 = double(k) / pieces, u1 = double(k + 1) / pieces;
      piece(cx0 + u0 * (cx1 - cx0), cy0 + u0 * (cy1 - cy0), cx0 + u1 * (cx1 - cx0), cy0 + u1 * (cy1 - cy0), hw);
    }
  }

  void marker(double cx, double cy, Shape shape) {
    if (!(std::abs(cx) < 1e7 && std::abs(cy) < 1e7)) return;
    const int c0 = std::max(x_, static_cast<int>(std::floor(cx - 7))), c1 = std::min(x_ + w_ - 1, static_cast<int>(std::ceil(cx + 7)));
    const int r0 = std::max(y_, static_cast<int>(std::floor(cy - 7))), r1 = std::min(y_ + h_ - 1, static_cast<int>(std::ceil(cy + 7)));
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) touch(c, r, 0.5 - marker_distance(shape, c + 0.5 - cx, r + 0.5 - cy));
  }

  // Blends rgba by coverage into the image; marks covered pixels in ink (same rectangle) if given.
  void blend(Image& image, const Rgba& rgba, std::vector<std::uint8_t>* ink) const {
    for (int r = std::max(y_, 0); r < std::min(y_ + h_, image.height); ++r)
      for (int c = std::max(x_, 0); c < std::min(x_ + w_, image.width); ++c) {
        const std::size_t i = std::size_t(r - y_) * w_ + (c - x_);
        const int a = static_cast<int>(c_[i] * rgba[3] + 0.5f);
        if (a <= 0) continue;
        std::uint8_t* p = image.rgba.data() + (std::size_t(r) * image.width + c) * 4;
        for (int ch = 0; ch < 3; ++ch) p[ch] = static_cast<std::uint8_t>((rgba[ch] * a + p[ch] * (255 - a) + 127) / 255);
        p[3] = static_cast<std::uint8_t>(std::max<int>(p[3], a));
        if (ink) (*ink)[i] = 1;
      }
  }

 private:
  void piece(double ax, double ay, double bx, double by, double hw) {
    const double reach = hw + 1.0;
    const int c0 = std::max(x_, static_cast<int>(std::floor(std::min(ax, bx) - reach)));
    const int c1 = std::min(x_ + w_ - 1, static_cast<int>(std::ceil(std::max(ax, bx) + reach)));
    const int r0 = std::max(y_, static_cast<int>(std::floor(std::min(ay, by) - reach)));
    const int r1 = std::min(y_ + h_ - 1, static_cast<int>(std::ceil(std::max(ay, by) + reach)));
    const double dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) {
        const double ux = c + 0.5 - ax, uy = r + 0.5 - ay;
        const double t = l2 > 0 ? std::clamp((ux * dx + uy * dy) / l2, 0.0, 1.0) : 0.0;
        const double ex = ux - t * dx, ey = uy - t * dy;
        // Box-filter approximation: full inside hw - 0.5, none beyond hw + 0.5.
        touch(c, r, hw + 0.5 - std::sqrt(ex * ex + ey * ey));
      }
  }

  void touch(int c, int r, double v) {
    if (v <= 0) return;
    float& p = c_[std::size_t(r - y_) * w_ + (c - x_)];
    p = std::max(p, static_cast<float>(std::min(v, 1.0)));
  }

  int x_, y_, w_, h_;
  std::vector<float> c_;
};

Rgba series_colour(const Series& s, std::size_t index) {
  if (s.rgba == Rgba{}) return kPalette[index % 8];
  Rgba c = s.rgba;
  if (c[3] == 0) c[3] = 255;
  return c;
}

Shape series_shape(std::size_t index) { return static_cast<Shape>((index / 8) % 4); }

void draw_series(Image& image, const PanelLayout& L, const Series& s, std::size_t index,
                 std::vector<std::uint8_t>& ink) {
  if (!s.line && !s.markers) return;
  Coverage cov(L.left, L.top, L.width, L.height);
  const Shape shape = series_shape(index);
  double px = 0, py = 0;
  std::size_t run = 0;  // shown points since the last gap
  const auto end_run = [&] {
    if (run == 1 && s.line && !s.markers) cov.segment(px, py, px, py, kHalfWidth);
    run = 0;
  };
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const double cx = L.column(s.x[i]), cy = L.row(s.y[i]);
    if (!std::isfinite(cx) || !std::isfinite(cy)) {
      end_run();
      continue;
    }
    if (s.line && run > 0) cov.segment(px, py, cx, cy, kHalfWidth);
    if (s.markers) cov.marker(cx, cy, shape);
    px = cx;
    py = cy;
    ++run;
  }
  end_run();
  cov.blend(image, series_colour(s, index), &ink);
}

void draw_bold(Image& image, int x, int y, const std::string& text, const Rgba& rgba, int scale) {
  draw_text(image, x, y, text, rgba, scale);
  draw_text(image, x + 1, y, text, rgba, scale);
}

void draw_frame(Image& image, int x, int y, int w, int h, const Rgba& rgba) {
  fill_rect(image, x, y, w, 1, rgba);
  fill_rect(image, x, y + h - 1, w, 1, rgba);
  fill_rect(image, x, y, 1, h, rgba);
  fill_rect(image, x + w - 1, y, 1, h, rgba);
}

// Legend in the corner of the plot area with the least ink (ties: top right, top left, bottom
// right, bottom left).
void draw_legend(Image& image, const PanelLayout& L, const Panel& p, const std::vector<std::uint8_t>& ink, int s) {
  std::vector<std::size_t> entries;
  for (std::size_t i = 0; i < p.series.size(); ++i)
    if (!p.series[i].label.empty()) entries.push_back(i);
  if (!p.legend || entries.empty()) return;
  const int pad = 5 * s, text_h = kGlyphHeight * s, row_h = text_h + 4 * s, swatch = 12 + 10 * s, inset = 8;
  int label_w = 0;
  for (std::size_t i : entries) label_w = std::max(label_w, text_size(p.series[i].label, s).width);
  const int w = pad + swatch + 5 * s + label_w + pad;
  const int h = 2 * pad + (static_cast<int>(entries.size()) - 1) * row_h + text_h;
  const int xl = L.left + inset, xr = L.left + L.width - inset - w;
  const int yt = L.top + inset, yb = L.top + L.height - inset - h;
  const std::array<std::pair<int, int>, 4> corners{{{xr, yt}, {xl, yt}, {xr, yb}, {xl, yb}}};
  long best = -1;
  std::pair<int, int> at = corners[0];
  for (const auto& [cx, cy] : corners) {
    long count = 0;
    for (int r = std::max(cy, L.top); r < std::min(cy + h, L.top + L.height); ++r)
      for (int c = std::max(cx, L.left); c < std::min(cx + w, L.left + L.width); ++c)
        count += ink[std::size_t(r - L.top) * L.width + (c - L.left)];
    if (best < 0 || count < best) best = count, at = {cx, cy};
  }
  const auto [x, y] = at;
  fill_rect(image, x, y, w, h, kLegendFill);
  draw_frame(image, x, y, w, h, kLegendFrame);
  for (std::size_t j = 0; j < entries.size(); ++j) {
    const Series& se = p.series[entries[j]];
    const int ty = y + pad + static_cast<int>(j) * row_h;
    const double mid = ty + std::round(3.5 * s);  // the middle of the capitals
    Coverage cov(x + pad - 2, ty - 4 * s, swatch + 4, text_h + 8 * s);
    if (se.line || !se.markers) cov.segment(x + pad, mid, x + pad + swatch, mid, kHalfWidth);
    if (se.markers) cov.marker(x + pad + 0.5 * swatch, mid, series_shape(entries[j]));
    cov.blend(image, series_colour(se, entries[j]), nullptr);
    draw_text(image, x + pad + swatch + 5 * s, ty, se.label, kText, s);
  }
}

Image draw_plan(const Plan& plan, const Figure& f) {
  Image image;
  image.width = plan.width;
  image.height = plan.height;
  image.rgba.assign(std::size_t(image.width) * image.height * 4, 255);
  const int s = plan.scale, text_h = kGlyphHeight * s;
  if (plan.title_y >= 0)
    draw_bold(image, (plan.width - text_size(f.title, 2 * s).width) / 2, plan.title_y, f.title, kText, 2 * s);

  for (std::size_t pi = 0; pi < plan.panels.size(); ++pi) {
    const PanelPlan& pp = plan.panels[pi];
    const PanelLayout& L = pp.layout;
    const Panel& panel = f.panels[pi];
    const int right = L.left + L.width - 1, bottom = L.top + L.height - 1;
    const auto col = [&](double v) { return static_cast<int>(std::floor(L.column(v))); };
    const auto row = [&](double v) { return static_cast<int>(std::floor(L.row(v))); };

    // Grid (inside the frame), minor first.
    for (const auto& [values, colour] : {std::pair{&pp.x.minor, kMinorGrid}, std::pair{&pp.x.ticks, kGrid}})
      for (double v : *values)
        if (const int c = col(v); c > L.left && c < right) fill_rect(image, c, L.top + 1, 1, L.height - 2, colour);
    for (const auto& [values, colour] : {std::pair{&pp.y.minor, kMinorGrid}, std::pair{&pp.y.ticks, kGrid}})
      for (double v : *values)
        if (const int r = row(v); r > L.top && r < bottom) fill_rect(image, L.left + 1, r, L.width - 2, 1, colour);

    std::vector<std::uint8_t> ink(std::size_t(L.width) * L.height, 0);
    for (std::size_t si = 0; si < panel.series.size(); ++si) draw_series(image, L, panel.series[si], si, ink);

    draw_frame(image, L.left, L.top, L.width, L.height, kFrame);
    for (double v : pp.x.ticks) fill_rect(image, col(v), bottom + 1, 1, kTick, kFrame);
    for (double v : pp.x.minor) fill_rect(image, col(v), bottom + 1, 1, kMinorTick, kFrame);
    for (double v : pp.y.ticks) fill_rect(image, L.left - kTick, row(v), kTick, 1, kFrame);
    for (double v : pp.y.minor) fill_rect(image, L.left - kMinorTick, row(v), kMinorTick, 1, kFrame);

    for (std::size_t i = 0; i < pp.y.ticks.size(); ++i) {
      const int w = text_size(pp.y.labels[i], s).width;
      draw_text(image, L.left - kTick - kTickGap - w, row(pp.y.ticks[i]) - 3 * s, pp.y.labels[i], kTickText, s);
    }
    int below = bottom + 1;
    if (pp.x_labels) {
      for (std::size_t i = 0; i < pp.x.ticks.size(); ++i) {
        const int w = text_size(pp.x.labels[i], s).width;
        const int x = std::clamp(col(pp.x.ticks[i]) - w / 2, 0, std::max(0, plan.width - w - 1));
        draw_text(image, x, below + kTick + kTickGap, pp.x.labels[i], kTickText, s);
      }
      below += kTick + kTickGap + text_h;
    }
    if (!pp.x_label.empty()) {
      const int w = text_size(pp.x_label, s).width;
      draw_text(image, std::max(0, L.left + (L.width - w) / 2), below + 6, pp.x_label, kText, s);
    }

    int y_label_end = 0;
    if (pp.y_label_y >= 0) {
      draw_text(image, kMargin, pp.y_label_y, panel.y.label, kText, s);
      y_label_end = kMargin + text_size(panel.y.label, s).width;
    }
    if (pp.title_y >= 0) {
      const int w = text_size(panel.title, s).width + 1;
      int x = L.left + (L.width - w) / 2;
      if (pp.title_beside_y_label) x = std::max(x, y_label_end + 16);
      draw_bold(image, std::max(0, std::min(x, plan.width - w - 1)), pp.title_y, panel.title, kText, s);
    }
    draw_legend(image, L, panel, ink, s);
  }
  return image;
}

}  // namespace

double PanelLayout::column(double x) const {
  if (!shown(x, x_log)) return kNaN;
  const double u = x_log ? (std::log10(x) - std::log10(x_min)) / (std::log10(x_max) - std::log10(x_min))
                         : (x - x_min) / (x_max - x_min);
  return left + 0.5 + u * (width - 1);
}

double PanelLayout::row(double y) const {
  if (!shown(y, y_log)) return kNaN;
  const double u = y_log ? (std::log10(y) - std::log10(y_min)) / (std::log10(y_max) - std::log10(y_min))
                         : (y - y_min) / (y_max - y_min);
  return top + 0.5 + (1.0 - u) * (height - 1);
}

std::vector<PanelLayout> layout_figure(const Figure& f) {
  const Plan plan = plan_figure(f);
  std::vector<PanelLayout> out;
  for (const PanelPlan& p : plan.panels) out.push_back(p.layout);
  return out;
}

Image draw_figure(const Figure& f) { return draw_plan(plan_figure(f), f); }

void write_figure_png(const std::string& path, const Figure& f) { write_png(path, draw_figure(f), 6); }

std::vector<double> nice_ticks(double lo, double hi, int target_count) {
  return nice_ticks_with_step(lo, hi, target_count, nullptr);
}

std::vector<double> log_ticks(double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo > 0) || !(hi > 0)) return {};
  if (lo > hi) std::swap(lo, hi);
  std::vector<double> ticks;
  for (int k = static_cast<int>(std::floor(std::log10(lo))) - 1; k <= static_cast<int>(std::ceil(std::log10(hi))) + 1;
       ++k) {
    const double v = scaled(1.0, k);
    if (v >= lo * (1 - 1e-12) && v <= hi * (1 + 1e-12)) ticks.push_back(std::clamp(v, lo, hi));
  }
  return ticks;
}

std::string format_tick(double v, double step) { return label_for(v, step, wants_exponent(snap_zero(v, step))); }

}  // namespace loopsim::render
