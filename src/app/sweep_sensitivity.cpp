// sweep_sensitivity: the linear fit per metric over the inputs that vary, its CSV, table and plot
// (see sweep_sensitivity.hpp).
#include "app/sweep_sensitivity.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <optional>

#include "app/sweep_report.hpp"  // unit_of
#include "app/sweep_text.hpp"
#include "render/plot.hpp"

namespace loopsim::sweep {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = Row::NaN;

std::optional<double> as_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (*end != '\0' || !std::isfinite(x)) return std::nullopt;
  return x;
}

// The plot's palette (render/plot.hpp's automatic one, given explicitly so that an input's fitted
// line has its points' colour).
const std::vector<std::array<std::uint8_t, 4>> kPalette = {{31, 119, 180, 255}, {255, 127, 14, 255}, {44, 160, 44, 255}, {214, 39, 40, 255},
                                                           {148, 103, 189, 255}, {140, 86, 75, 255}, {227, 119, 194, 255}, {23, 190, 207, 255}};

// A metric of a row: an ISO 7401 figure, or one of the solver figures error,
// max_position_violation, steps.
double value(const Row& r, const std::string& m) {
  if (m == "error") return r.error;
  if (m == "max_position_violation") return r.max_pi;
  if (m == "steps") return r.steps < 0 ? kNaN : static_cast<double>(r.steps);
  return metric(r, m);
}

}  // namespace

Sensitivity fit_sensitivity(const Plan& p, const Collected& c) {
  Sensitivity s;
  auto& inputs = s.inputs;
  auto& lo = s.lo;
  auto& hi = s.hi;
  auto& ok = s.ok;
  for (const Row& r : c.rows)
    if (r.status == "ok") ok.push_back(&r);
  for (const auto& k : p.inputs) {
    double a = std::numeric_limits<double>::infinity(), b = -a;
    bool numeric = !ok.empty();
    for (const Row* r : ok) {
      const auto x = as_number(r->values.count(k) ? r->values.at(k) : "");
      if (!x) numeric = false;
      else a = std::min(a, *x), b = std::max(b, *x);
    }
    if (numeric && b > a) inputs.push_back(k), lo.push_back(a), hi.push_back(b);
  }
  if (inputs.empty()) return s;
  std::vector<std::string> metrics = c.metric_names;
  for (const char* m : {"error", "max_position_violation", "steps"}) metrics.push_back(m);
  const size_t K = inputs.size();
  std::vector<SensitivityFit>& fits = s.fits;
  for (const auto& m : metrics) {
    std::vector<const Row*> use;
    for (const Row* r : ok)
      if (std::isfinite(value(*r, m))) use.push_back(r);
    if (use.size() < K + 2) continue;  // at least one degree of freedom for R^2
    Eigen::MatrixXd X(use.size(), K + 1);
    Eigen::VectorXd y(use.size());
    for (size_t i = 0; i < use.size(); ++i) {
      X(i, 0) = 1;
      for (size_t k = 0; k < K; ++k) X(i, k + 1) = (*as_number(use[i]->values.at(inputs[k])) - lo[k]) / (hi[k] - lo[k]);
      y(i) = value(*use[i], m);
    }
    SensitivityFit f;
    f.metric = m;
    f.runs = use.size();
    f.mean = y.mean();
    const double ss_tot = (y.array() - f.mean).square().sum();
    if (!(ss_tot > 0)) continue;  // the metric does not change
    const Eigen::VectorXd b = X.colPivHouseholderQr().solve(y);
    f.r2 = 1 - (y - X * b).squaredNorm() / ss_tot;
    for (size_t k = 0; k < K; ++k) f.effect.push_back(b(k + 1));
    fits.push_back(std::move(f));
  }
  return s;
}

std::string write_sensitivity(const Plan& p, const Collected& c, const fs::path& dir, std::ostream& out) {
  std::error_code ec;
  fs::remove(dir / "sensitivity.csv", ec);
  fs::remove(dir / "sensitivity.png", ec);
  const Sensitivity s = fit_sensitivity(p, c);
  const auto& inputs = s.inputs;
  const auto& lo = s.lo;
  const auto& hi = s.hi;
  const auto& ok = s.ok;
  const auto& fits = s.fits;
  const size_t K = inputs.size();
  if (fits.empty()) return "";
  auto short_key = [](const std::string& k) { return k.rfind("model_overrides.", 0) == 0 ? k.substr(16) : k; };
  auto pct = [](const SensitivityFit& f, size_t k) { return std::abs(f.mean) > 0 ? 100 * f.effect[k] / std::abs(f.mean) : kNaN; };
  {
    std::ofstream csv(dir / "sensitivity.csv");
    csv << "metric,input,input_lo,input_hi,effect,effect_percent_of_mean,metric_mean,r2,runs\n";
    for (const auto& f : fits)
      for (size_t k = 0; k < K; ++k)
        csv << csv_field(f.metric) << "," << csv_field(inputs[k]) << "," << full(lo[k]) << "," << full(hi[k]) << "," << full(f.effect[k]) << ","
            << full(pct(f, k)) << "," << full(f.mean) << "," << full(f.r2) << "," << f.runs << "\n";
  }
  out << "Sensitivity (a linear fit per metric over " << ok.size() << " ok runs; effect = the metric's change from the low to the high end of\n"
      << "each input's sampled range, the others held; in % of the metric's mean):\n";
  std::vector<std::string> head = {"metric", "mean", "R^2"};
  for (const auto& k : inputs) head.push_back(short_key(k));
  std::vector<std::vector<std::string>> cells;
  for (const auto& f : fits) {
    std::vector<std::string> v = {f.metric, fmt(f.mean, 4), fmt(f.r2, 3)};
    for (size_t k = 0; k < K; ++k) v.push_back(fmt(f.effect[k], 3) + " (" + fmt(pct(f, k), 2) + " %)");
    cells.push_back(std::move(v));
  }
  std::vector<size_t> w(head.size());
  for (size_t i = 0; i < head.size(); ++i) {
    w[i] = head[i].size();
    for (const auto& v : cells) w[i] = std::max(w[i], v[i].size());
  }
  auto line = [&](const std::vector<std::string>& v) {
    std::string l = " ";
    for (size_t i = 0; i < v.size(); ++i) {
      // The first column left-aligned, the others right-aligned.
      l.push_back(' ');
      if (i) l.append(w[i] - v[i].size(), ' ');
      l.append(v[i]);
      if (!i) l.append(w[i] - v[i].size(), ' ');
    }
    out << l << "\n";
  };
  line(head);
  for (const auto& v : cells) line(v);

  // The plot: the metrics the inputs move most (largest |effect| in % of the mean), each against
  // every input scaled to its range, with the fitted line of that input through the mean.
  // Solver figures (error, pi, steps) are in the table, not the plot; metrics the fit explains
  // poorly (R^2 < 0.9: noise, or a response far from linear) only when no other is left.
  std::vector<const SensitivityFit*> order, poor;
  for (const auto& f : fits)
    if (f.metric != "error" && f.metric != "max_position_violation" && f.metric != "steps") (f.r2 >= 0.9 ? order : poor).push_back(&f);
  if (order.empty()) order = poor;
  if (order.empty()) return "  sensitivity: " + (dir / "sensitivity.csv").string() + " (no plot: only solver figures vary)";
  auto strength = [&](const SensitivityFit* f) {
    double m = 0;
    for (size_t k = 0; k < K; ++k) m = std::max(m, std::isfinite(pct(*f, k)) ? std::abs(pct(*f, k)) : 0.0);
    return m;
  };
  std::stable_sort(order.begin(), order.end(), [&](const SensitivityFit* a, const SensitivityFit* b) { return strength(a) > strength(b); });
  // A vehicle study: the steady-state ISO 7401 figures (yaw rate, lateral acceleration, roll,
  // sideslip) are what is compared first; other studies: the four metrics moved most.
  std::vector<const SensitivityFit*> steady;
  for (const auto& f : fits)
    if (f.metric.size() > 13 && f.metric.compare(f.metric.size() - 13, 13, ".steady_state") == 0) steady.push_back(&f);
  if (!steady.empty()) order = steady;
  if (order.size() > 4) order.resize(4);
  render::Figure fig;
  fig.width = 1100;
  fig.title = "sensitivity: " + fs::path(p.scene).stem().string() + " (" + std::to_string(ok.size()) + " runs" +
              (p.sample.is_null() ? std::string() : ", " + p.sample.value("design", std::string()) + " design") + ")";
  for (const SensitivityFit* f : order) {
    render::Panel panel;
    panel.title = f->metric + ": linear fit R^2 = " + fmt(f->r2, 3) + "; points = runs, lines = each input's fitted effect";
    panel.x.label = "input scaled to its sampled range (0 = low, 1 = high)";
    panel.y.label = f->metric + " [" + unit_of(f->metric.substr(0, f->metric.find('.'))) + "]";
    if (f->metric.find(".overshoot") != std::string::npos) panel.y.label = f->metric + " [1]";
    if (f->metric.find("_time_s") != std::string::npos) panel.y.label = f->metric + " [s]";
    for (size_t k = 0; k < K; ++k) {
      render::Series pts;
      pts.label = short_key(inputs[k]) + ": " + fmt(f->effect[k], 3) + " (" + fmt(pct(*f, k), 2) + " %)";
      pts.markers = true;
      pts.line = false;
      pts.rgba = kPalette[k % kPalette.size()];
      for (const Row* r : ok)
        if (std::isfinite(value(*r, f->metric))) {
          pts.x.push_back((*as_number(r->values.at(inputs[k])) - lo[k]) / (hi[k] - lo[k]));
          pts.y.push_back(value(*r, f->metric));
        }
      panel.series.push_back(std::move(pts));
    }
    for (size_t k = 0; k < K; ++k) {
      render::Series fit;  // the colour of its points
      fit.rgba = kPalette[k % kPalette.size()];
      fit.x = {0.0, 1.0};
      fit.y = {f->mean - 0.5 * f->effect[k], f->mean + 0.5 * f->effect[k]};
      panel.series.push_back(std::move(fit));
    }
    fig.panels.push_back(std::move(panel));
  }
  try {
    render::write_figure_png((dir / "sensitivity.png").string(), fig);
  } catch (const std::exception& e) {
    return std::string("  sensitivity.png not written: ") + e.what();
  }
  return "  sensitivity: " + (dir / "sensitivity.csv").string() + ", plot " + (dir / "sensitivity.png").string();
}

// sweep.csv, the diagram, the table and the front. Exit code: 1 when no run succeeded or the
// reference run did not.

}  // namespace loopsim::sweep
