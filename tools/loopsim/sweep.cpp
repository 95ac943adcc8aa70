// loopsim sweep SCENE.yaml [--grid KEY=V1,V2,...]... [--sample N --range KEY=LO:HI...] [--jobs N] [--out DIR] [--plan-only] [--resume] [--set KEY=V]...
// loopsim sweep --collect DIR... [--out DIR]
//
// Work-precision sweeps: the Cartesian product of the --grid values, each grid point one
// `loopsim run` process (this executable, /proc/self/exe), at most --jobs at once; the error of
// every run against the scene's `reference` block, or else against a reference run made here at
// much tighter settings; DIR/sweep.csv, DIR/work_precision.png (CPU time against error, log-log)
// and the Pareto front (the cheapest run reaching each decade of accuracy).
//
// Beyond one machine: --plan-only writes DIR/jobs.txt (one shell command per line, for GNU
// parallel), DIR/sweep.sbatch (a Slurm job array over those lines) and DIR/plan.json, and
// `--collect DIR` builds the same table, diagram and front from the finished run folders (the
// missing and failed runs' commands in DIR/missing.txt; --resume runs them here).
//
// Parameter studies: --sample N draws N design points over the --range KEY=LO:HI keys (usually
// model_overrides.*), each run with the grid's product; sweep.csv gains the ISO 7401 figures, and
// the sensitivity summary (a linear fit per metric) goes to sensitivity.csv and sensitivity.png.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "app/run_summary.hpp"
#include "commands.hpp"
#include "stop_signals.hpp"
#include "io/reference_error.hpp"
#include "parse/scene_yaml.hpp"
#include "parse/urdf.hpp"
#include "sim/vehicle_channels.hpp"
#include "render/plot.hpp"

extern char** environ;

namespace loopsim::cli {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const std::string kTolerance = "solver.tolerance";
const std::string kStep = "solver.step";

// Bad command-line input: one line on stderr, exit 2.
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Options {
  std::string scene;
  std::vector<std::string> grid;
  std::vector<std::string> sets;
  std::vector<std::string> reference_sets;
  int jobs = 0;
  std::string out;
  bool plan_only = false;
  std::vector<std::string> collect;
  int sample = 0;                    // --sample N: N design points over the --range keys
  std::vector<std::string> ranges;   // KEY=LO:HI
  std::string design = "lhs";        // lhs | uniform | normal
  std::uint64_t seed = 1;
  std::string error_columns;         // comma-separated: per-column errors and one diagram panel each
  bool resume = false;
};

std::string fmt(double x, int precision = 3) {
  if (!std::isfinite(x)) return std::isnan(x) ? "-" : (x > 0 ? "inf" : "-inf");
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", precision, x);
  return b;
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

bool is_fixed_step(const std::string& integrator) { return integrator == "rk4" || integrator == "implicit"; }

// ---------------------------------------------------------------------------------------------
// The grid

struct GridAxis {
  std::string key;
  std::vector<std::string> values;
};

// A strictly positive finite number, or nullopt.
std::optional<double> positive_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (*end != '\0' || !std::isfinite(x) || !(x > 0)) return std::nullopt;
  return x;
}

// "1e-03", "3e-05", "2.5e-07": a value of a log range, written without rounding noise.
std::string decade_text(double mantissa, int exponent) {
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", mantissa);
  char e[16];
  std::snprintf(e, sizeof e, "e%s%02d", exponent < 0 ? "-" : "+", std::abs(exponent));
  std::string s = std::string(b) + e;
  if (s.find("e+") != std::string::npos) s.erase(s.find("e+") + 1, 1);  // "1e03", not "1e+03"
  return s;
}

// KEY=V1,V2,... or KEY=HI:LO (every decade from HI down to LO).
GridAxis parse_grid(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw BadInput("--grid '" + text + "': not of the form KEY=V1,V2,... or KEY=HI:LO");
  GridAxis a;
  a.key = text.substr(0, eq);
  const std::string spec = text.substr(eq + 1);
  if (spec.empty()) throw BadInput("--grid '" + text + "': no values");
  const auto colon = spec.find(':');
  if (colon != std::string::npos && spec.find(',') == std::string::npos) {
    const auto hi = positive_number(spec.substr(0, colon));
    const auto lo = positive_number(spec.substr(colon + 1));
    if (!hi || !lo)
      throw BadInput("--grid '" + text + "': a range HI:LO needs two positive numbers (e.g. 1e-3:1e-10)");
    if (!(*hi > *lo)) throw BadInput("--grid '" + text + "': a range HI:LO needs HI > LO (it runs from HI down to LO by decades)");
    int e0 = static_cast<int>(std::floor(std::log10(*hi)));
    double m = *hi / std::pow(10.0, e0);
    if (m >= 9.9999999999) m /= 10, ++e0;
    if (m < 1.0 - 1e-12) m *= 10, --e0;
    m = std::round(m * 1e9) / 1e9;
    for (int k = 0;; ++k) {
      const double v = m * std::pow(10.0, e0 - k);
      if (v < *lo * (1 - 1e-9)) break;
      a.values.push_back(decade_text(m, e0 - k));
      if (a.values.size() > 60) throw BadInput("--grid '" + text + "': more than 60 decades");
    }
    return a;
  }
  // Commas inside brackets belong to a value: gravity=[0,0,-9.81],[0,0,-1.62] is two values.
  std::string v;
  int depth = 0;
  for (size_t i = 0; i <= spec.size(); ++i) {
    const char c = i < spec.size() ? spec[i] : ',';
    if (c == '[' || c == '{') ++depth;
    if (c == ']' || c == '}') --depth;
    if (c == ',' && depth <= 0) {
      if (v.empty()) throw BadInput("--grid '" + text + "': an empty value in the list");
      a.values.push_back(v);
      v.clear();
    } else {
      v += c;
    }
  }
  if ((a.key == kTolerance || a.key == kStep))
    for (const std::string& v : a.values)
      if (!positive_number(v)) throw BadInput("--grid '" + text + "': " + a.key + " values must be positive numbers ('" + v + "' is not)");
  return a;
}

// The steps of the fixed-step integrators (rk4, implicit) for a tolerance grid without an explicit
// solver.step grid: the loosest tolerance gets 1e-2 s, the next 5e-3, then 2e-3, 1e-3, 5e-4, ...
double mapped_step(size_t rank) {
  static const double m[3] = {1.0, 0.5, 0.2};
  return m[rank % 3] * std::pow(10.0, -2.0 - static_cast<double>(rank / 3));
}

std::string step_text(double h) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", h);
  return b;
}

std::string sanitize(const std::string& s) {
  std::string r;
  for (char c : s) r += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+') ? c : '-';
  return r;
}

// ---------------------------------------------------------------------------------------------
// Sampling designs (--sample N --range KEY=LO:HI ... --design lhs|uniform|normal --seed S)
//
// The generator is written out here (splitmix64, a 53-bit uniform, Box-Muller) rather than taken
// from <random>, whose distributions differ between standard libraries: the same seed gives the
// same runs on every machine.

struct SampleRange {
  std::string key;
  double lo = 0, hi = 0;
};

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : x_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (x_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  size_t below(size_t n) { return static_cast<size_t>(uniform() * static_cast<double>(n)); }

 private:
  std::uint64_t x_;
};

SampleRange parse_range(const std::string& text) {
  const auto eq = text.find('=');
  const auto colon = text.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || eq == 0 || colon == std::string::npos)
    throw BadInput("--range '" + text + "': not of the form KEY=LO:HI");
  auto number = [&](const std::string& v) {
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !std::isfinite(x)) throw BadInput("--range '" + text + "': '" + v + "' is not a number");
    return x;
  };
  SampleRange r{text.substr(0, eq), number(text.substr(eq + 1, colon - eq - 1)), number(text.substr(colon + 1))};
  if (!(r.hi > r.lo)) throw BadInput("--range '" + text + "': needs LO < HI");
  return r;
}

// n points, one value per range each, in [lo, hi]. lhs: each range cut into n equal strata, one
// point in each, the strata of different keys paired by independent random permutations
// (McKay, Beckman & Conover 1979); uniform: independent uniform values; normal: mean (lo+hi)/2 and
// standard deviation (hi-lo)/4, truncated to [lo, hi] by drawing again.
std::vector<std::vector<double>> sample_design(const std::vector<SampleRange>& ranges, int n, const std::string& design, std::uint64_t seed) {
  SplitMix64 rng(seed);
  std::vector<std::vector<double>> pts(n, std::vector<double>(ranges.size()));
  for (size_t k = 0; k < ranges.size(); ++k) {
    const double lo = ranges[k].lo, hi = ranges[k].hi;
    if (design == "lhs") {
      std::vector<size_t> perm(n);
      for (int i = 0; i < n; ++i) perm[i] = i;
      for (size_t i = perm.size(); i > 1; --i) std::swap(perm[i - 1], perm[rng.below(i)]);  // Fisher-Yates
      for (int i = 0; i < n; ++i) pts[i][k] = lo + (hi - lo) * (static_cast<double>(perm[i]) + rng.uniform()) / n;
    } else if (design == "uniform") {
      for (int i = 0; i < n; ++i) pts[i][k] = lo + (hi - lo) * rng.uniform();
    } else {
      const double mean = 0.5 * (lo + hi), sd = 0.25 * (hi - lo);
      for (int i = 0; i < n; ++i) {
        double x;
        do {
          const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();  // u1 in (0, 1]
          x = mean + sd * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
        } while (x < lo || x > hi);
        pts[i][k] = x;
      }
    }
  }
  return pts;
}

// A sampled value as a --set value: 6 significant digits, the text being the value the run uses.
std::string sample_text(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

// ---------------------------------------------------------------------------------------------
// The plan: what runs, where, with which settings

struct RunSpec {
  std::string id;
  fs::path dir;                              // absolute
  std::vector<std::string> settings;         // the grid's --set values (after the fixed ones)
  std::map<std::string, std::string> values;  // column -> value ("" = not set for this run)
};

struct Plan {
  fs::path base;                             // DIR
  std::string scene;                         // absolute
  std::vector<std::string> sets;             // fixed --set values, before every run's settings
  std::vector<GridAxis> grid;
  std::vector<std::string> columns;          // grid keys in sweep.csv (solver.step added when mapped)
  std::vector<RunSpec> runs;
  bool scene_reference = false;              // errors from the scene's reference block
  bool no_reference = false;                 // a parameter study without a reference block: no errors
  std::optional<RunSpec> reference_run;      // else from this run
  std::string reference_output;              // ... compared on this CSV
  std::string reference_description;
  std::string step_note;                     // how fixed-step integrators got their steps
  fs::path exe;
  json sample;                               // the design (--sample), or null
  std::vector<std::string> inputs;           // the columns the runs' inputs are in (sample keys, then grid keys)
  std::vector<std::string> error_columns;    // --error-columns: per-column errors and diagram panels
};

const char* kStepMapping =
    "fixed-step integrators (rk4, implicit) do not use solver.tolerance: with a tolerance grid and no solver.step grid, "
    "the k-th loosest tolerance runs them at solver.step = 1e-2, 5e-3, 2e-3, 1e-3, 5e-4, ... s (k = 1, 2, ...); "
    "an explicit --grid solver.step=... is used for them instead, and only for them";

std::vector<std::string> run_argv(const Plan& p, const RunSpec& r) {
  std::vector<std::string> a = {p.exe.string(), "run", p.scene, "--out", r.dir.string(), "--quiet"};
  for (const auto& s : p.sets) a.insert(a.end(), {"--set", s});
  for (const auto& s : r.settings) a.insert(a.end(), {"--set", s});
  return a;
}

// Every argument in single quotes (a ' as '\''): the shell takes each as one word, whatever it
// holds. jobs.txt is one command per line and the sbatch script is read line by line, so text with
// a line break or another control character cannot be written there at all (refused, BadInput).
std::string shell_quote(const std::string& s) {
  for (const char c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      throw BadInput("'" + SourceLocation::one_line(s) +
                     "' holds a line break or another control character, which a line of jobs.txt or the sbatch script cannot hold");
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string job_line(const Plan& p, const RunSpec& r) {
  std::vector<std::string> q;
  for (const auto& a : run_argv(p, r)) q.push_back(shell_quote(a));
  const std::string d = shell_quote(r.dir.string());
  return "rm -rf " + d + " && mkdir -p " + d + " && " + join(q, " ") + " > " + shell_quote((r.dir / "log.txt").string()) + " 2>&1";
}

// The scene with the fixed sets and `more`; InputError as bad input naming what caused it.
Scene parse_with(const Options& o, const std::vector<std::string>& more, const std::string& culprit) {
  std::vector<std::string> sets = o.sets;
  sets.insert(sets.end(), more.begin(), more.end());
  try {
    return parse_scene_file(o.scene, sets);
  } catch (const InputError& e) {
    if (culprit.empty() || e.where().file != "--set") throw BadInput(e.what());
    throw BadInput(culprit + ": " + e.message());
  }
}

// The first CSV output of a scene: points, then joints, channels, bodies ("" when none).
std::string first_csv_output(const Scene& s) {
  if (!s.outputs.points.empty()) return "points";
  if (s.outputs.all_joints || !s.outputs.joints.empty()) return "joints";
  if (s.outputs.channels) return "channels";
  if (s.outputs.all_bodies || !s.outputs.bodies.empty()) return "bodies";
  return "";
}

std::vector<std::string> error_columns(const std::string& text) {
  std::vector<std::string> cols;
  if (text.empty()) return cols;
  std::stringstream split(text);
  for (std::string c; std::getline(split, c, ',');) {
    if (c.empty()) throw BadInput("--error-columns '" + text + "': an empty column name");
    if (std::find(cols.begin(), cols.end(), c) == cols.end()) cols.push_back(c);
  }
  return cols;
}

Plan make_plan(const Options& o) {
  Plan p;
  std::error_code ec;
  p.exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find this executable through /proc/self/exe: " + ec.message());
  if (!fs::exists(o.scene)) throw BadInput(SourceLocation{o.scene, 0}.prefix() + ": error: no such scene file");
  p.scene = fs::absolute(o.scene).lexically_normal().string();
  p.sets = o.sets;
  const Scene base = parse_with(o, {}, "");  // the scene and the fixed --set values
  p.base = fs::absolute(o.out.empty() ? fs::path("out") / (base.name + "_sweep") : fs::path(o.out)).lexically_normal();

  std::set<std::string> keys;
  std::vector<SampleRange> ranges;
  for (const std::string& t : o.ranges) {
    SampleRange r = parse_range(t);
    if (!keys.insert(r.key).second) throw BadInput("--range: the key '" + r.key + "' is given twice");
    for (const double v : {r.lo, r.hi}) parse_with(o, {r.key + "=" + sample_text(v)}, "--range '" + t + "'");
    ranges.push_back(std::move(r));
  }
  if (o.sample > 0 && ranges.empty()) throw BadInput("--sample " + std::to_string(o.sample) + ": give the ranges to sample, --range KEY=LO:HI (repeatable)");
  if (o.sample <= 0 && !ranges.empty()) throw BadInput("--range: give the number of runs with --sample N");
  if (o.design != "lhs" && o.design != "uniform" && o.design != "normal")
    throw BadInput("--design '" + o.design + "': unknown (known: lhs, uniform, normal)");
  std::vector<std::vector<std::string>> samples;  // settings of each design point
  if (o.sample > 0) {
    if (o.sample > 100000) throw BadInput("--sample " + std::to_string(o.sample) + ": more than 100000 runs");
    for (const auto& pt : sample_design(ranges, o.sample, o.design, o.seed)) {
      std::vector<std::string> set;
      for (size_t k = 0; k < ranges.size(); ++k) set.push_back(ranges[k].key + "=" + sample_text(pt[k]));
      samples.push_back(std::move(set));
    }
    json r = json::array();
    for (const auto& x : ranges) r.push_back({{"key", x.key}, {"lo", x.lo}, {"hi", x.hi}});
    p.sample = {{"n", o.sample}, {"design", o.design}, {"seed", o.seed}, {"ranges", r}};
    for (const auto& x : ranges) p.columns.push_back(x.key);
  }
  for (const std::string& g : o.grid) {
    GridAxis a = parse_grid(g);
    if (!keys.insert(a.key).second) throw BadInput("--grid: the key '" + a.key + "' is given twice");
    // Every value alone on the scene: unknown keys and bad values name their --grid.
    for (const std::string& v : a.values) parse_with(o, {a.key + "=" + v}, "--grid '" + g + "'");
    p.grid.push_back(std::move(a));
  }

  const GridAxis* tol = nullptr;
  const GridAxis* step = nullptr;
  std::vector<const GridAxis*> series;
  for (const auto& a : p.grid) {
    if (a.key == kTolerance)
      tol = &a;
    else if (a.key == kStep)
      step = &a;
    else
      series.push_back(&a);
  }
  for (const auto& a : p.grid) p.columns.push_back(a.key);
  p.inputs = p.columns;

  // Ranks of the tolerances, loosest first (for the fixed-step mapping).
  std::vector<double> tol_sorted;
  if (tol)
    for (const auto& v : tol->values) tol_sorted.push_back(*positive_number(v));
  std::sort(tol_sorted.begin(), tol_sorted.end(), std::greater<>());
  auto tol_rank = [&](const std::string& v) {
    return static_cast<size_t>(std::find(tol_sorted.begin(), tol_sorted.end(), *positive_number(v)) - tol_sorted.begin());
  };

  // Cartesian product of the series axes (first axis slowest), then the accuracy axis each
  // integrator uses.
  struct Point {
    std::vector<std::string> settings;
    std::map<std::string, std::string> values;
    std::vector<std::string> id_parts;
  };
  std::vector<Point> points;
  std::vector<size_t> idx(series.size(), 0);
  bool mapped = false, any_fixed = false;
  // The design points (slowest), each with the Cartesian product of the grid.
  if (samples.empty()) samples.emplace_back();
  for (const std::vector<std::string>& sample : samples)
  for (bool more = true; more;) {
    Point base_point;
    for (const std::string& kv : sample) {
      base_point.settings.push_back(kv);
      base_point.values[kv.substr(0, kv.find('='))] = kv.substr(kv.find('=') + 1);
    }
    for (size_t i = 0; i < series.size(); ++i) {
      const std::string& v = series[i]->values[idx[i]];
      base_point.settings.push_back(series[i]->key + "=" + v);
      base_point.values[series[i]->key] = v;
      base_point.id_parts.push_back(sanitize(v));
    }
    const Scene sc = parse_with(o, base_point.settings, "--grid (" + join(base_point.settings, " ") + ")");
    const bool fixed = is_fixed_step(sc.solver.integrator);
    any_fixed = any_fixed || fixed;
    std::vector<std::pair<std::string, std::string>> accuracy;  // (key, value)
    if (fixed && step)
      for (const auto& v : step->values) accuracy.push_back({kStep, v});
    else if (fixed && tol) {
      for (const auto& v : tol->values) accuracy.push_back({kStep, step_text(mapped_step(tol_rank(v)))});
      mapped = true;
    } else if (!fixed && tol)
      for (const auto& v : tol->values) accuracy.push_back({kTolerance, v});
    if (accuracy.empty()) accuracy.push_back({"", ""});
    for (const auto& [k, v] : accuracy) {
      Point pt = base_point;
      if (!k.empty()) {
        pt.settings.push_back(k + "=" + v);
        pt.values[k] = v;
        pt.id_parts.push_back((k == kStep ? "h" : "tol") + sanitize(v));
        parse_with(o, pt.settings, "--grid (" + join(pt.settings, " ") + ")");
      }
      points.push_back(std::move(pt));
    }
    // Next combination.
    more = false;
    for (size_t i = series.size(); i-- > 0;) {
      if (++idx[i] < series[i]->values.size()) {
        more = true;
        break;
      }
      idx[i] = 0;
    }
  }
  // Model overrides name elements of the model: checked once here against the model spec (the
  // first run and the ranges' ends), so that a misspelt name is one error, not every run failing.
  auto check_model = [&](const std::vector<std::string>& settings, const std::string& culprit) {
    const Scene sc = parse_with(o, settings, culprit);
    if (sc.model_overrides.empty()) return;
    Diagnostics d;
    UrdfOptions uo = scene_model_options(sc, {});
    uo.resolve_meshes = false;
    try {
      load_model_spec(sc.model, uo, d);
    } catch (const InputError& e) {
      if (culprit.empty() || e.where().file != "--set") throw BadInput(e.what());
      throw BadInput(culprit + ": " + e.message());
    }
  };
  if (!points.empty())
    check_model(points.front().settings, points.front().settings.empty() ? "" : "--grid/--range (" + join(points.front().settings, " ") + ")");
  for (const auto& r : ranges)
    for (const double v : {r.lo, r.hi}) check_model({r.key + "=" + sample_text(v)}, "--range " + r.key);
  if (mapped && !step) {
    p.columns.push_back(kStep);
    p.step_note = kStepMapping;
  } else if (step && !any_fixed) {
    p.step_note = "the solver.step grid is not used: it applies to the fixed-step integrators (rk4, implicit) only, and no run uses one";
  } else if (step && tol) {
    p.step_note = "solver.step grid for the fixed-step integrators (rk4, implicit), solver.tolerance grid for the adaptive ones";
  }
  const size_t width = std::max<size_t>(3, std::to_string(points.size()).size());
  for (size_t i = 0; i < points.size(); ++i) {
    std::string n = std::to_string(i + 1);
    n.insert(0, width - n.size(), '0');
    RunSpec r;
    r.id = n + (points[i].id_parts.empty() ? "" : "_" + join(points[i].id_parts, "_"));
    r.dir = p.base / "runs" / r.id;
    r.settings = points[i].settings;
    for (const auto& c : p.columns) r.values[c] = points[i].values.count(c) ? points[i].values.at(c) : "";
    p.runs.push_back(std::move(r));
  }

  // The reference: the scene's block, or a run at much tighter settings; none for a parameter
  // study (a design, or model values on the grid) of a scene without a block, whose runs are
  // different models, so that one tight run is no reference for them.
  bool model_study = !ranges.empty();
  for (const auto& k : p.inputs) model_study = model_study || k.rfind("model_overrides.", 0) == 0;
  if (!base.reference && model_study) {
    if (!o.reference_sets.empty())
      throw BadInput("--reference-set: a parameter study (--sample, or model_overrides on the grid) makes no reference run");
    p.no_reference = true;
    p.reference_description = "nothing: a parameter study without a reference block in the scene measures no error";
  } else if (base.reference) {
    if (!o.reference_sets.empty())
      throw BadInput("--reference-set: the scene has a reference block, so the sweep makes no reference run");
    p.scene_reference = true;
    p.reference_description = "the scene's reference block (" + base.reference->output + ".csv: " + join(base.reference->columns, ", ") +
                              "; " + (base.reference->source.empty() ? (base.reference->file.empty() ? "inline values" : base.reference->file)
                                                                    : base.reference->source) + ")";
  } else {
    p.reference_output = first_csv_output(base);
    if (p.reference_output.empty())
      throw BadInput(SourceLocation{o.scene, 0}.prefix() + ": error: the scene writes no CSV output to compare (add outputs.points/joints/bodies or a reference block)");
    double tightest = base.solver.tolerance;
    if (tol) tightest = tol_sorted.back();
    const double t = std::max(1e-13, std::min(1e-12, tightest / 1000.0));
    const std::string method = (base.solver.method == "mlp" || base.solver.method == "lp") ? base.solver.method : "mlp";
    RunSpec r;
    r.id = "reference";
    r.dir = p.base / "runs" / "reference";
    r.settings = {"solver.integrator=dopri5", "solver.method=" + method, "solver.tolerance=" + step_text(t),
                  "solver.projection_tolerance=" + step_text(t)};
    for (const std::string& s : o.reference_sets) {  // a key given again replaces the default
      const std::string key = s.substr(0, s.find('='));
      auto same = std::find_if(r.settings.begin(), r.settings.end(), [&](const std::string& d) { return d.substr(0, d.find('=')) == key; });
      if (same != r.settings.end())
        *same = s;
      else
        r.settings.push_back(s);
    }
    parse_with(o, r.settings, o.reference_sets.empty() ? "the reference run" : "--reference-set");
    p.reference_run = r;
    std::vector<std::string> shown;
    for (const auto& s : r.settings) shown.push_back(s.rfind("solver.", 0) == 0 ? s.substr(7) : s);
    p.reference_description = "a reference run made by the sweep (" + join(shown, " ") + "), compared on " + p.reference_output + ".csv";
  }
  p.error_columns = error_columns(o.error_columns);
  if (!p.error_columns.empty()) {
    if (p.no_reference) throw BadInput("--error-columns: " + p.reference_description);
    // The compared columns, where they are known before any run: the reference block's, or the
    // vehicle channels'.
    std::vector<std::string> known;
    if (base.reference) known = base.reference->columns;
    else if (p.reference_output == "channels") known.assign(VehicleChannels::columns().begin() + 1, VehicleChannels::columns().end());
    for (const auto& col : p.error_columns)
      if (!known.empty() && std::find(known.begin(), known.end(), col) == known.end())
        throw BadInput("--error-columns: '" + col + "' is not a compared column of " + (base.reference ? base.reference->output : p.reference_output) +
                       ".csv (" + join(known, ", ") + ")");
  }
  return p;
}

json plan_json(const Plan& p) {
  json j;
  j["version"] = 1;
  j["scene"] = p.scene;
  j["sets"] = p.sets;
  auto& g = j["grid"] = json::array();
  for (const auto& a : p.grid) g.push_back({{"key", a.key}, {"values", a.values}});
  j["columns"] = p.columns;
  if (!p.step_note.empty()) j["step_mapping"] = p.step_note;
  j["executable"] = p.exe.string();
  auto run = [&](const RunSpec& r) {
    json x;
    x["id"] = r.id;
    x["dir"] = fs::relative(r.dir, p.base).string();
    x["settings"] = r.settings;
    x["values"] = json::object();
    for (const auto& c : p.columns)
      if (r.values.count(c)) x["values"][c] = r.values.at(c);
    x["command"] = job_line(p, r);
    return x;
  };
  auto& ref = j["reference"] = json::object();
  ref["kind"] = p.scene_reference ? "scene" : p.no_reference ? "none" : "run";
  ref["description"] = p.reference_description;
  if (p.reference_run) {
    ref["run"] = run(*p.reference_run);
    ref["output"] = p.reference_output;
  }
  auto& runs = j["runs"] = json::array();
  for (const auto& r : p.runs) runs.push_back(run(r));
  j["inputs"] = p.inputs;
  if (!p.sample.is_null()) j["sample"] = p.sample;
  if (!p.error_columns.empty()) j["error_columns"] = p.error_columns;
  return j;
}

Plan plan_from_json(const fs::path& file) {
  std::ifstream in(file);
  json j;
  try {
    j = json::parse(in);
  } catch (const std::exception& e) {
    throw BadInput(file.string() + ": error: not a sweep plan (" + e.what() + ")");
  }
  Plan p;
  p.base = fs::absolute(file.parent_path()).lexically_normal();
  try {
    p.scene = j.at("scene").get<std::string>();
    p.sets = j.at("sets").get<std::vector<std::string>>();
    for (const auto& a : j.at("grid")) p.grid.push_back({a.at("key").get<std::string>(), a.at("values").get<std::vector<std::string>>()});
    p.columns = j.at("columns").get<std::vector<std::string>>();
    if (j.contains("step_mapping")) p.step_note = j["step_mapping"].get<std::string>();
    p.exe = j.value("executable", std::string());
    auto run = [&](const json& x) {
      RunSpec r;
      r.id = x.at("id").get<std::string>();
      r.dir = p.base / x.at("dir").get<std::string>();  // relative to the plan: the folder may have moved
      r.settings = x.at("settings").get<std::vector<std::string>>();
      for (const auto& c : p.columns) r.values[c] = x.at("values").value(c, std::string());
      return r;
    };
    const json& ref = j.at("reference");
    p.scene_reference = ref.at("kind") == "scene";
    p.no_reference = ref.at("kind") == "none";
    p.reference_description = ref.value("description", std::string());
    p.inputs = j.value("inputs", p.columns);
    if (j.contains("sample")) p.sample = j["sample"];
    p.error_columns = j.value("error_columns", std::vector<std::string>());
    if (!p.scene_reference && !p.no_reference) {
      p.reference_run = run(ref.at("run"));
      p.reference_output = ref.at("output").get<std::string>();
    }
    for (const auto& x : j.at("runs")) p.runs.push_back(run(x));
  } catch (const nlohmann::json::exception& e) {
    throw BadInput(file.string() + ": error: not a sweep plan (" + e.what() + ")");
  }
  return p;
}

// ---------------------------------------------------------------------------------------------
// Running the plan here: at most `jobs` processes at once

struct Finished {
  int exit_code = -1;  // -1: killed by a signal
  std::string note;
  double wall = 0;
};

std::vector<Finished> run_all(const Plan& p, const std::vector<const RunSpec*>& jobs, int max_jobs) {
  std::vector<Finished> done(jobs.size());
  std::map<pid_t, std::pair<size_t, std::chrono::steady_clock::time_point>> running;
  size_t next = 0, finished = 0;
  auto start = [&](size_t i) {
    const RunSpec& r = *jobs[i];
    std::error_code ec;
    fs::remove_all(r.dir, ec);
    fs::create_directories(r.dir);
    const std::vector<std::string> argv = run_argv(p, r);
    std::vector<char*> cargv;
    for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
    cargv.push_back(nullptr);
    const std::string log = (r.dir / "log.txt").string();
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, cargv[0], &fa, nullptr, cargv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
      done[i].note = std::string("could not start: ") + std::strerror(rc);
      ++finished;
      return;
    }
    running[pid] = {i, std::chrono::steady_clock::now()};
  };
  // SIGINT/SIGTERM (stop_signals.hpp): no new run starts; the running ones get SIGTERM once (a
  // terminal's Ctrl-C reached them already as SIGINT; a second SIGINT would end them by the default
  // action, a SIGTERM only confirms the stop) and end as runs do, with status "interrupted".
  bool forwarded = false;
  while (finished < jobs.size()) {
    if (stop_signal()) {
      if (!forwarded)
        for (const auto& [pid, info] : running) ::kill(pid, SIGTERM);
      forwarded = true;
      if (running.empty()) break;
    }
    while (!stop_signal() && next < jobs.size() && static_cast<int>(running.size()) < max_jobs) start(next++);
    if (running.empty()) continue;
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);  // polled, so that a stop is seen within 20 ms
    if (pid == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;  // not one of ours
    const auto [i, t0] = it->second;
    running.erase(it);
    Finished& f = done[i];
    f.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (WIFEXITED(status))
      f.exit_code = WEXITSTATUS(status);
    else if (WIFSIGNALED(status))
      f.note = "killed by signal " + std::to_string(WTERMSIG(status));
    ++finished;
    std::fprintf(stderr, "sweep: [%zu/%zu] %s: %s (%.2f s)\n", finished, jobs.size(), jobs[i]->id.c_str(),
                 f.exit_code == 0 ? "ok" : f.exit_code == 1 ? "failed" : f.exit_code == 2 ? "bad input" : f.note.c_str(), f.wall);
  }
  return done;
}

// ---------------------------------------------------------------------------------------------
// Collecting: summaries and errors into rows

struct Row {
  std::string id;
  fs::path dir;
  std::map<std::string, std::string> values;
  std::string status = "missing";  // ok | failed | error | missing
  double error = kNaN;
  std::string worst_column;  // where the error is reached
  double worst_t = kNaN;
  std::string error_source;
  std::string message;
  double wall = kNaN, cpu = kNaN, max_pi = kNaN;
  long steps = -1, rhs = -1, factorizations = -1, projection_iterations = -1;
  std::string method, integrator;
  double tolerance = kNaN, step = kNaN;
  std::string series;
  double accuracy = kNaN;  // tolerance (adaptive) or step (fixed): larger is looser
  std::vector<std::pair<std::string, double>> metrics;  // ISO 7401 figures (summary.json), in its order
  std::vector<ColumnError> column_errors;               // per compared column
};

// The ISO 7401 step-steer figures of a summary as metric columns ("yaw_rate_deg_s.steady_state").
std::vector<std::pair<std::string, double>> iso_metrics(const RunSummary& s) {
  std::vector<std::pair<std::string, double>> m;
  if (!s.iso7401) return m;
  for (const auto& [channel, r] : *s.iso7401) {
    m.emplace_back(channel + ".steady_state", r.steady_state);
    m.emplace_back(channel + ".response_time_s", r.response_time);
    m.emplace_back(channel + ".peak_value", r.peak_value);
    m.emplace_back(channel + ".peak_time_s", r.peak_time);
    m.emplace_back(channel + ".overshoot", r.overshoot);
  }
  return m;
}

// DIR/summary.json, or why there is none to use.
std::optional<RunSummary> read_summary(const fs::path& dir, std::string& why) {
  try {
    auto s = read_run_summary(dir);
    if (!s) why = "no summary.json in " + dir.string() + " (not run, or not finished)";
    return s;
  } catch (const RunSummaryError& e) {
    why = "unreadable summary.json: " + e.detail();
    return std::nullopt;
  }
}

// The last line of the run's log (its error message), if any.
std::string last_log_line(const fs::path& dir) {
  std::ifstream in(dir / "log.txt");
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// Fills a row from its run folder's summary.json (not the error).
void read_row(Row& row) {
  std::string why;
  const auto s = read_summary(row.dir, why);
  if (!s) {
    row.status = "missing";
    row.message = why;
    if (const std::string l = last_log_line(row.dir); !l.empty()) row.message += "; log: " + l;
    return;
  }
  const std::string status = s->status.empty() ? "failed" : s->status;
  row.status = status == "ok" ? "ok" : "failed";
  if (status == "running" || status == "interrupted")  // killed, or stopped by a signal
    row.message = "not finished (summary.json says " + status + ")";
  else if (row.status == "failed")
    row.message = s->failure.empty() ? "the run failed" : s->failure;
  row.wall = s->stats.wall_time_s;
  row.cpu = s->stats.cpu_time_s;
  row.steps = s->stats.steps;
  row.rhs = s->stats.rhs_evaluations;
  row.factorizations = s->stats.factorizations;
  row.projection_iterations = s->stats.projection_iterations;
  row.max_pi = s->stats.max_position_violation;
  row.method = s->method;
  row.integrator = s->integrator;
  row.tolerance = s->tolerance;
  row.step = s->step;
  row.accuracy = is_fixed_step(row.integrator) ? row.step : row.tolerance;
  if (row.status == "ok") row.metrics = iso_metrics(*s);
}

// The scene copy of a run folder with its overrides (for the reference block).
std::optional<Scene> scene_of_run(const fs::path& dir) {
  try {
    const auto s = read_run_summary(dir);
    if (!s) return std::nullopt;
    return parse_scene_file((dir / "scene.yaml").string(), s->overrides.value_or(std::vector<std::string>{}));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void error_from_scene_reference(Row& row) {
  std::string why;
  const auto s = read_summary(row.dir, why);
  if (s && s->reference_error) {
    const ReferenceErrorRecord& x = *s->reference_error;
    if (!x.failure.empty()) {
      row.status = "error";
      row.message = x.failure;
      row.error_source = "scene reference";
      return;
    }
    row.error = x.error.max_abs;
    row.column_errors = x.error.per_column;
    row.worst_column = x.error.worst_column;
    row.worst_t = x.error.worst_t;
    row.error_source = "scene reference: " + (x.error.source.empty() ? std::string("the scene's reference block") : x.error.source);
    return;
  }
  // A run folder from a loopsim without the comparison in run: compare here.
  const auto scene = scene_of_run(row.dir);
  if (!scene || !scene->reference) {
    row.status = "error";
    row.message = "the run has no reference_error in summary.json and its scene.yaml no reference block";
    return;
  }
  try {
    const ReferenceError e = compare_with_reference(*scene->reference, row.dir.string());
    row.error = e.max_abs;
    row.column_errors = e.per_column;
    row.worst_column = e.worst_column;
    row.worst_t = e.worst_t;
    row.error_source = "scene reference: " + e.source;
  } catch (const InputError& e) {
    row.status = "error";
    row.message = e.what();
  }
}

struct Collected {
  std::vector<Row> rows;
  std::vector<std::string> metric_names;  // union of the rows' metrics, in order of appearance
  std::string reference_note;  // what the errors are measured against
  bool reference_ok = true;
};

Collected collect_rows(const Plan& p) {
  Collected c;
  std::optional<Row> ref;
  if (p.reference_run) {
    ref = Row{};
    ref->id = p.reference_run->id;
    ref->dir = p.reference_run->dir;
    read_row(*ref);
    c.reference_ok = ref->status == "ok";
    c.reference_note = "errors against " + p.reference_description;
    if (!c.reference_ok)
      c.reference_note += "\n  THE REFERENCE RUN " + ref->dir.string() + " is " + ref->status + ": " + ref->message +
                          (ref->status == "missing" ? " (it must finish before --collect)" : "");
  } else {
    c.reference_note = "errors against " + p.reference_description;
  }
  std::vector<std::string> series_keys;
  for (const auto& k : p.columns)
    if (k != kTolerance && k != kStep) series_keys.push_back(k);
  for (const RunSpec& r : p.runs) {
    Row row;
    row.id = r.id;
    row.dir = r.dir;
    row.values = r.values;
    read_row(row);
    if (row.status == "ok" && p.no_reference) {
      row.error_source = "none (a parameter study)";
    } else if (row.status == "ok") {
      if (p.scene_reference) {
        error_from_scene_reference(row);
      } else if (!c.reference_ok) {
        row.error_source = "reference run " + ref->status;
      } else {
        row.error_source = "reference run (" + join(p.reference_run->settings, " ") + ") on " + p.reference_output + ".csv";
        try {
          const ReferenceError e = compare_runs(row.dir.string(), ref->dir.string(), p.reference_output);
          row.error = e.max_abs;
          row.column_errors = e.per_column;
          row.worst_column = e.worst_column;
          row.worst_t = e.worst_t;
        } catch (const InputError& e) {
          row.status = "error";
          row.message = e.what();
        }
      }
    }
    std::vector<std::string> label;
    for (const auto& k : series_keys) label.push_back(row.values[k]);
    row.series = label.empty() ? (row.method.empty() ? std::string("runs") : row.method + ", " + row.integrator) : join(label, ", ");
    for (const auto& [name, v] : row.metrics)
      if (std::find(c.metric_names.begin(), c.metric_names.end(), name) == c.metric_names.end()) c.metric_names.push_back(name);
    c.rows.push_back(std::move(row));
  }
  return c;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::string full(double x) {
  if (std::isnan(x)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}
std::string integer(long x) { return x < 0 ? "" : std::to_string(x); }

const ColumnError* column_error(const Row& r, const std::string& column) {
  for (const ColumnError& e : r.column_errors)
    if (e.column == column) return &e;
  return nullptr;
}

double metric(const Row& r, const std::string& name) {
  for (const auto& [n, v] : r.metrics)
    if (n == name) return v;
  return kNaN;
}

void write_sweep_csv(const Plan& p, const Collected& c, const fs::path& path) {
  std::ofstream f(path);
  std::vector<std::string> header = {"id"};
  header.insert(header.end(), p.columns.begin(), p.columns.end());
  for (const char* h : {"status", "error", "error_source", "worst_column", "worst_t", "wall_time_s", "cpu_time_s", "steps", "rhs_evaluations", "factorizations",
                        "projection_iterations", "max_position_violation"})
    header.push_back(h);
  for (const auto& col : p.error_columns) header.insert(header.end(), {csv_field("error_" + col), csv_field("rel_error_" + col)});
  for (const auto& m : c.metric_names) header.push_back(csv_field(m));
  header.push_back("message");
  f << join(header, ",") << "\n";
  for (const Row& r : c.rows) {
    std::vector<std::string> v = {csv_field(r.id)};
    for (const auto& k : p.columns) v.push_back(csv_field(r.values.count(k) ? r.values.at(k) : ""));
    v.insert(v.end(), {r.status, full(r.error), csv_field(r.error_source), csv_field(r.worst_column), full(r.worst_t), full(r.wall), full(r.cpu), integer(r.steps), integer(r.rhs),
                       integer(r.factorizations), integer(r.projection_iterations), full(r.max_pi)});
    for (const auto& col : p.error_columns) {
      const ColumnError* e = column_error(r, col);
      v.push_back(e ? full(e->max_abs) : "");
      v.push_back(e && e->reference_range > 0 ? full(e->max_abs / e->reference_range) : "");
    }
    for (const auto& m : c.metric_names) v.push_back(full(metric(r, m)));
    v.push_back(csv_field(r.message));
    f << join(v, ",") << "\n";
  }
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

// The unit of an output column from its name (loopsim's CSVs spell it as a suffix).
std::string unit_of(const std::string& column) {
  auto ends = [&](const char* suffix) {
    const std::string x = suffix;
    return column.size() >= x.size() && column.compare(column.size() - x.size(), x.size(), x) == 0;
  };
  if (ends("_deg_s")) return "deg/s";
  if (ends("_m_s2")) return "m/s^2";
  if (ends("_m_s")) return "m/s";
  if (ends("_deg")) return "deg";
  if (ends("_n")) return "N";
  if (ends("_g")) return "g";
  if (ends("_m")) return "m";
  if (ends(".x") || ends(".y") || ends(".z")) return "m";
  if (ends(".vx") || ends(".vy") || ends(".vz")) return "m/s";
  if (ends(".qw") || ends(".qx") || ends(".qy") || ends(".qz")) return "1";
  return "its unit";
}

bool drawable(const Row& r) { return r.status == "ok" && std::isfinite(r.error) && r.error > 0 && r.cpu > 0; }

// Returns a note for the report.
std::string write_diagram(const Plan& p, const Collected& c, const fs::path& path) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<const Row*>> by_series;
  std::vector<std::string> not_drawn;
  for (const Row& r : c.rows) {
    if (!by_series.count(r.series)) order.push_back(r.series);
    by_series[r.series];
    if (drawable(r))
      by_series[r.series].push_back(&r);
    else
      not_drawn.push_back(r.id + " (" + (r.status == "ok" ? std::string("no error") : r.status) + ")");
  }
  render::Figure f;
  f.width = 1100;
  f.height = 760;
  f.title = "work-precision: " + fs::path(p.scene).stem().string() + " (" + std::to_string(c.rows.size()) + " runs)";
  render::Panel panel;
  std::string ptitle = "error against the scene's reference block";
  if (!p.scene_reference) {
    std::vector<std::string> short_settings;
    if (p.reference_run)
      for (const auto& s : p.reference_run->settings) short_settings.push_back(s.rfind("solver.", 0) == 0 ? s.substr(7) : s);
    ptitle = "max abs difference in " + p.reference_output + ".csv from the reference run (" + join(short_settings, " ") + ")";
  }
  if (!not_drawn.empty()) {
    std::string list;
    for (size_t i = 0; i < not_drawn.size() && list.size() < 90; ++i) list += (i ? ", " : "") + not_drawn[i];
    if (list.size() >= 90 && not_drawn.size() > 1) list += ", ...";
    ptitle += "; not drawn: " + list;
  }
  // One panel for the old figure (the largest difference over every column), or one per
  // --error-columns column, in that column's unit.
  bool any = false;
  auto add_panel = [&](const std::string& title, const std::string& ylabel, const std::function<double(const Row&)>& y) {
    render::Panel panel;
    panel.title = title;
    panel.x.label = "CPU time [s]";
    panel.x.log = true;
    panel.y.label = ylabel;
    panel.y.log = true;
    for (const auto& name : order) {
      auto pts = by_series[name];
      std::stable_sort(pts.begin(), pts.end(), [](const Row* a, const Row* b) { return a->accuracy > b->accuracy; });
      render::Series s;
      s.label = name;
      s.markers = true;
      for (const Row* r : pts) {
        s.x.push_back(r->cpu);
        s.y.push_back(y(*r));
        any = any || (std::isfinite(s.y.back()) && s.y.back() > 0);
      }
      panel.series.push_back(std::move(s));
    }
    f.panels.push_back(std::move(panel));
  };
  if (p.error_columns.empty()) {
    add_panel(ptitle, "max abs error", [](const Row& r) { return r.error; });
  } else {
    f.height = 0;  // 300 px per panel
    const auto semicolon = ptitle.find(';');
    const std::string against = p.scene_reference ? "the scene's reference block"
                                                  : ptitle.substr(ptitle.find("from ") + 5, semicolon == std::string::npos ? std::string::npos
                                                                                                                           : semicolon - ptitle.find("from ") - 5);
    for (size_t i = 0; i < p.error_columns.size(); ++i) {
      const std::string& col = p.error_columns[i];
      add_panel("max abs difference in " + col + " from " + against + (i == 0 && semicolon != std::string::npos ? ptitle.substr(semicolon) : ""),
                "abs error in " + col + " [" + unit_of(col) + "]",
                [&col](const Row& r) {
                  const ColumnError* e = column_error(r, col);
                  return e ? e->max_abs : kNaN;
                });
    }
  }
  if (!any) return "  work_precision.png not written: no run with an error to draw";
  try {
    render::write_figure_png(path.string(), f);
  } catch (const std::exception& e) {
    return std::string("  work_precision.png not written: ") + e.what();
  }
  return "  diagram: " + path.string();
}

std::string settings_of(const Plan& p, const Row& r) {
  std::vector<std::string> s;
  for (const auto& k : p.columns)
    if (r.values.count(k) && !r.values.at(k).empty()) s.push_back(k + "=" + r.values.at(k));
  return s.empty() ? "scene settings" : join(s, " ");
}

void print_table(const Plan& p, const Collected& c, std::ostream& out) {
  std::vector<std::string> head = {"id"};
  for (const auto& k : p.columns) head.push_back(k.rfind("solver.", 0) == 0 ? k.substr(7) : k);
  head.insert(head.end(), {"status", "error"});
  for (const auto& col : p.error_columns) head.push_back(col + " [" + unit_of(col) + "]");
  for (const char* h : {"cpu s", "wall s", "steps", "rhs", "factor.", "proj.it", "max pi", "worst at"}) head.push_back(h);
  std::vector<std::vector<std::string>> cells;
  for (const Row& r : c.rows) {
    std::vector<std::string> v = {r.id};
    for (const auto& k : p.columns) v.push_back(r.values.count(k) && !r.values.at(k).empty() ? r.values.at(k) : "-");
    v.insert(v.end(), {r.status, fmt(r.error)});
    for (const auto& col : p.error_columns) {
      const ColumnError* e = column_error(r, col);
      v.push_back(e ? fmt(e->max_abs) : "-");
    }
    v.insert(v.end(), {fmt(r.cpu, 4), fmt(r.wall, 4), integer(r.steps), integer(r.rhs), integer(r.factorizations),
                       integer(r.projection_iterations), fmt(r.max_pi),
                       r.worst_column.empty() ? std::string() : r.worst_column + " t=" + fmt(r.worst_t, 4)});
    cells.push_back(std::move(v));
  }
  std::vector<size_t> w(head.size());
  for (size_t i = 0; i < head.size(); ++i) {
    w[i] = head[i].size();
    for (const auto& v : cells) w[i] = std::max(w[i], v[i].size());
  }
  const size_t first_number = 1 + p.columns.size() + 1;  // after id, the settings and status
  auto line = [&](const std::vector<std::string>& v) {
    std::string s = " ";
    for (size_t i = 0; i < v.size(); ++i) {
      const std::string pad(w[i] - v[i].size(), ' ');
      s += " " + (i >= first_number && i + 1 < v.size() ? pad + v[i] : v[i] + pad);
    }
    while (!s.empty() && s.back() == ' ') s.pop_back();
    out << s << "\n";
  };
  line(head);
  for (const auto& v : cells) line(v);
  for (const Row& r : c.rows)
    if (r.status != "ok") out << "  " << r.id << " " << r.status << ": " << r.message << "\n";
}

// For each decade of accuracy the cheapest run (CPU time) reaching it.
void print_pareto(const Plan& p, const Collected& c, std::ostream& out, const fs::path& csv) {
  std::vector<const Row*> ok;
  for (const Row& r : c.rows)
    if (r.status == "ok" && std::isfinite(r.error) && std::isfinite(r.cpu)) ok.push_back(&r);
  std::ofstream f(csv);
  f << "level,id,cpu_time_s,error,settings\n";
  if (ok.empty()) {
    out << "Pareto front: no run with a measured error.\n";
    return;
  }
  double worst = 0, best = std::numeric_limits<double>::infinity();
  for (const Row* r : ok) worst = std::max(worst, r->error), best = std::min(best, r->error);
  int k = worst > 0.1 ? static_cast<int>(std::ceil(std::log10(worst) - 1e-12)) : -1;
  const int k_end = best > 0 ? static_cast<int>(std::floor(std::log10(best) + 1e-12)) : -16;
  out << "Pareto front (the cheapest run, by CPU time, reaching each accuracy):\n";
  for (; k >= std::max(k_end, -16); --k) {
    const double level = std::pow(10.0, k);
    const Row* cheapest = nullptr;
    for (const Row* r : ok)
      if (r->error <= level * (1 + 1e-12) && (!cheapest || r->cpu < cheapest->cpu)) cheapest = r;
    if (!cheapest) break;
    char lv[16];
    std::snprintf(lv, sizeof lv, "1e%+03d", k);
    out << "  error <= " << lv << ": " << cheapest->id << "  (" << settings_of(p, *cheapest) << ")  CPU " << fmt(cheapest->cpu, 3)
        << " s, error " << fmt(cheapest->error) << "\n";
    f << lv << "," << csv_field(cheapest->id) << "," << full(cheapest->cpu) << "," << full(cheapest->error) << ","
      << csv_field(settings_of(p, *cheapest)) << "\n";
  }
}

// ---------------------------------------------------------------------------------------------
// Sensitivity: a linear fit per metric over the numeric inputs that vary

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

struct Sensitivity {
  std::string metric;
  std::vector<double> effect;  // per input: change of the metric over the input's sampled range
  double mean = kNaN, r2 = kNaN;
  size_t runs = 0;
};

// y = b0 + sum_k b_k u_k with u_k the input scaled to [0, 1] over its sampled range, by least
// squares over the ok runs: b_k is the metric's change from the low to the high end of input k
// with the others held (exact for a linear response; R^2 says how linear it is).
std::string write_sensitivity(const Plan& p, const Collected& c, const fs::path& dir, std::ostream& out) {
  std::vector<std::string> inputs;
  std::vector<double> lo, hi;
  std::vector<const Row*> ok;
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
  std::error_code ec;
  fs::remove(dir / "sensitivity.csv", ec);
  fs::remove(dir / "sensitivity.png", ec);
  if (inputs.empty()) return "";
  std::vector<std::string> metrics = c.metric_names;
  for (const char* m : {"error", "max_position_violation", "steps"}) metrics.push_back(m);
  auto value = [](const Row& r, const std::string& m) {
    if (m == "error") return r.error;
    if (m == "max_position_violation") return r.max_pi;
    if (m == "steps") return r.steps < 0 ? kNaN : static_cast<double>(r.steps);
    return metric(r, m);
  };
  const size_t K = inputs.size();
  std::vector<Sensitivity> fits;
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
    Sensitivity f;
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
  if (fits.empty()) return "";
  auto short_key = [](const std::string& k) { return k.rfind("model_overrides.", 0) == 0 ? k.substr(16) : k; };
  auto pct = [](const Sensitivity& f, size_t k) { return std::abs(f.mean) > 0 ? 100 * f.effect[k] / std::abs(f.mean) : kNaN; };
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
    for (size_t i = 0; i < v.size(); ++i) l += " " + (i ? std::string(w[i] - v[i].size(), ' ') + v[i] : v[i] + std::string(w[i] - v[i].size(), ' '));
    out << l << "\n";
  };
  line(head);
  for (const auto& v : cells) line(v);

  // The plot: the metrics the inputs move most (largest |effect| in % of the mean), each against
  // every input scaled to its range, with the fitted line of that input through the mean.
  // Solver figures (error, pi, steps) are in the table, not the plot; metrics the fit explains
  // poorly (R^2 < 0.9: noise, or a response far from linear) only when no other is left.
  std::vector<const Sensitivity*> order, poor;
  for (const auto& f : fits)
    if (f.metric != "error" && f.metric != "max_position_violation" && f.metric != "steps") (f.r2 >= 0.9 ? order : poor).push_back(&f);
  if (order.empty()) order = poor;
  if (order.empty()) return "  sensitivity: " + (dir / "sensitivity.csv").string() + " (no plot: only solver figures vary)";
  auto strength = [&](const Sensitivity* f) {
    double m = 0;
    for (size_t k = 0; k < K; ++k) m = std::max(m, std::isfinite(pct(*f, k)) ? std::abs(pct(*f, k)) : 0.0);
    return m;
  };
  std::stable_sort(order.begin(), order.end(), [&](const Sensitivity* a, const Sensitivity* b) { return strength(a) > strength(b); });
  // A vehicle study: the steady-state ISO 7401 figures (yaw rate, lateral acceleration, roll,
  // sideslip) are what is compared first; other studies: the four metrics moved most.
  std::vector<const Sensitivity*> steady;
  for (const auto& f : fits)
    if (f.metric.size() > 13 && f.metric.compare(f.metric.size() - 13, 13, ".steady_state") == 0) steady.push_back(&f);
  if (!steady.empty()) order = steady;
  if (order.size() > 4) order.resize(4);
  render::Figure fig;
  fig.width = 1100;
  fig.title = "sensitivity: " + fs::path(p.scene).stem().string() + " (" + std::to_string(ok.size()) + " runs" +
              (p.sample.is_null() ? std::string() : ", " + p.sample.value("design", std::string()) + " design") + ")";
  for (const Sensitivity* f : order) {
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
int report(const Plan& p, const fs::path& out_dir) {
  const Collected c = collect_rows(p);
  // An --error-columns name no run compared (known only now for points, joints and bodies): bad
  // input, before anything is written; the runs stay, to be collected again with the right name.
  for (const std::string& col : p.error_columns) {
    const Row* compared = nullptr;
    bool found = false;
    for (const Row& r : c.rows) {
      if (!r.column_errors.empty() && !compared) compared = &r;
      found = found || column_error(r, col);
    }
    if (compared && !found) {
      std::vector<std::string> names;
      for (const ColumnError& e : compared->column_errors) names.push_back(e.column);
      throw BadInput("--error-columns: no run compared a column '" + col + "' (compared: " + join(names, ", ") + ")");
    }
  }
  fs::create_directories(out_dir);
  write_sweep_csv(p, c, out_dir / "sweep.csv");
  const std::string diagram = write_diagram(p, c, out_dir / "work_precision.png");
  std::ostringstream out;
  size_t n_ok = 0;
  for (const Row& r : c.rows) n_ok += r.status == "ok";
  out << "loopsim sweep " << p.scene << ": " << c.rows.size() << " runs, " << n_ok << " ok, " << c.rows.size() - n_ok << " not";
  out << ".\n  " << c.reference_note << ".\n";
  if (!p.step_note.empty()) out << "  " << p.step_note << ".\n";
  print_table(p, c, out);
  print_pareto(p, c, out, out_dir / "pareto.csv");
  const std::string sensitivity = write_sensitivity(p, c, out_dir, out);
  out << "  table: " << (out_dir / "sweep.csv").string() << "\n" << diagram << "\n";
  if (!sensitivity.empty()) out << sensitivity << "\n";
  std::cout << out.str();
  // Runs not done (no summary.json, or one that never finished) and failed runs: their commands
  // in missing.txt, for `parallel < missing.txt` or a Slurm array; `--resume` runs them here.
  std::vector<std::string> missing, again;
  std::vector<const RunSpec*> redo;
  if (p.reference_run && !c.reference_ok) redo.push_back(&*p.reference_run);
  for (size_t i = 0; i < c.rows.size(); ++i) {
    if (c.rows[i].status == "missing") missing.push_back(c.rows[i].id);
    if (c.rows[i].status == "missing" || c.rows[i].status == "failed") redo.push_back(&p.runs[i]);
  }
  std::error_code ec;
  fs::remove(out_dir / "missing.txt", ec);
  if (!redo.empty() && !p.exe.empty()) {
    std::ofstream f(out_dir / "missing.txt");
    for (const RunSpec* r : redo) f << job_line(p, *r) << "\n";
  }
  if (!c.reference_ok) {
    std::cerr << "loopsim sweep:0: error: the reference run did not succeed; no error could be measured\n";
    return kExitFailed;
  }
  if (!missing.empty()) {
    std::string ids;
    for (size_t i = 0; i < missing.size() && i < 10; ++i) ids += (i ? ", " : "") + missing[i];
    if (missing.size() > 10) ids += ", ...";
    std::cerr << "loopsim sweep:0: error: " << missing.size() << " of " << c.rows.size() << " runs missing (" << ids
              << "): not in the table; run them (" << (p.exe.empty() ? std::string("the sweep again with --resume")
                                                                      : (out_dir / "missing.txt").string() + ", or the sweep again with --resume")
              << "), then collect again\n";
    return kExitFailed;
  }
  if (n_ok == 0) {
    std::cerr << "loopsim sweep:0: error: every run failed\n";
    return kExitFailed;
  }
  return kExitOk;
}

// --collect without a plan: the run folders given (or DIR/runs/* of a sweep folder); the settings
// from each summary.json's overrides, the grid keys those that differ between the runs.
Plan plan_from_run_dirs(const std::vector<fs::path>& dirs) {
  Plan p;
  std::vector<std::pair<fs::path, std::vector<std::string>>> runs;
  std::optional<fs::path> reference;
  for (const fs::path& d : dirs) {
    if (d.filename() == "reference") {
      reference = d;
      continue;
    }
    std::vector<std::string> sets;
    std::string why;
    if (const auto s = read_summary(d, why); s && s->overrides) {
      sets = *s->overrides;
      if (p.scene.empty()) p.scene = s->scene;
    }
    runs.emplace_back(d, sets);
  }
  if (runs.empty()) throw BadInput("--collect: no run folders (folders with summary.json) found");
  // KEY=VALUE per run; keys that are not the same in all runs are the grid.
  std::vector<std::map<std::string, std::string>> kv(runs.size());
  std::vector<std::string> keys;
  for (size_t i = 0; i < runs.size(); ++i)
    for (const auto& s : runs[i].second) {
      const auto eq = s.find('=');
      if (eq == std::string::npos) continue;
      const std::string k = s.substr(0, eq);
      kv[i][k] = s.substr(eq + 1);
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
    }
  for (const auto& k : keys) {
    bool varies = false;
    for (size_t i = 0; i < runs.size(); ++i)
      if (!kv[i].count(k) || !kv[0].count(k) || kv[i][k] != kv[0][k]) varies = true;
    if (varies) p.columns.push_back(k);
  }
  // The accuracy keys after the others, as a planned sweep writes them.
  std::stable_partition(p.columns.begin(), p.columns.end(), [](const std::string& k) { return k != kTolerance && k != kStep; });
  for (size_t i = 0; i < runs.size(); ++i) {
    RunSpec r;
    r.dir = runs[i].first;
    r.id = r.dir.filename().string();
    for (const auto& k : p.columns) r.values[k] = kv[i].count(k) ? kv[i][k] : "";
    p.runs.push_back(std::move(r));
  }
  std::sort(p.runs.begin(), p.runs.end(), [](const RunSpec& a, const RunSpec& b) { return a.id < b.id; });
  p.inputs = p.columns;
  if (reference) {
    RunSpec r;
    r.id = "reference";
    r.dir = *reference;
    // Its settings: its overrides, less those every run shares (the sweep's fixed --set values).
    std::string why;
    if (const auto s = read_summary(*reference, why); s && s->overrides)
      for (const auto& o : *s->overrides) {
        const auto eq = o.find('=');
        const std::string k = o.substr(0, eq), v = eq == std::string::npos ? "" : o.substr(eq + 1);
        bool shared = true;
        for (const auto& m : kv) shared = shared && m.count(k) && m.at(k) == v;
        if (!shared) r.settings.push_back(o);
      }
    p.reference_run = r;
    const auto scene = scene_of_run(*reference);
    p.reference_output = scene ? first_csv_output(*scene) : "";
    if (p.reference_output.empty()) throw BadInput("--collect: cannot tell which CSV to compare from " + (*reference / "scene.yaml").string());
    p.reference_description = "the reference run " + reference->string() + ", compared on " + p.reference_output + ".csv";
  } else if (const auto scene = scene_of_run(p.runs.front().dir); scene && !scene->reference) {
    // A parameter study's runs: nothing to measure an error against.
    p.no_reference = true;
    p.reference_description = "nothing: the runs' scene has no reference block and no run folder is named 'reference'";
  } else {
    p.scene_reference = true;
    p.reference_description = "the scene's reference block (no run folder named 'reference' among the folders)";
  }
  return p;
}

int collect(const Options& o) {
  std::vector<fs::path> dirs;
  std::optional<Plan> plan;
  fs::path default_out;
  for (const std::string& a : o.collect) {
    const fs::path d = fs::absolute(a).lexically_normal();
    if (!fs::is_directory(d)) throw BadInput("--collect '" + a + "': no such folder");
    if (fs::exists(d / "plan.json")) {
      if (o.collect.size() > 1) throw BadInput("--collect '" + a + "': a sweep folder (with plan.json) must be collected alone");
      plan = plan_from_json(d / "plan.json");
      default_out = d;
    } else if (fs::exists(d / "summary.json") || fs::exists(d / "scene.yaml") || fs::exists(d / "log.txt")) {
      dirs.push_back(d);
    } else if (fs::is_directory(d / "runs")) {
      for (const auto& e : fs::directory_iterator(d / "runs"))
        if (e.is_directory()) dirs.push_back(e.path());
      default_out = d;
    } else {
      throw BadInput("--collect '" + a + "': neither a sweep folder (plan.json, runs/) nor a run folder (summary.json)");
    }
  }
  if (!plan) {
    plan = plan_from_run_dirs(dirs);
    if (default_out.empty()) {
      const fs::path parent = dirs.front().parent_path();
      default_out = parent.filename() == "runs" ? parent.parent_path() : parent;
    }
  }
  if (!o.error_columns.empty()) plan->error_columns = error_columns(o.error_columns);
  return report(*plan, o.out.empty() ? default_out : fs::absolute(o.out));
}

void write_plan_files(const Plan& p, int jobs) {
  // Every line first: an argument that cannot be written (a line break) stops before any file is.
  std::vector<std::string> lines;
  if (p.reference_run) lines.push_back(job_line(p, *p.reference_run));
  for (const auto& r : p.runs) lines.push_back(job_line(p, r));
  shell_quote((p.base / "slurm-%A_%a.out").string());  // checked: the #SBATCH line holds it
  fs::create_directories(p.base / "runs");
  std::ofstream(p.base / "plan.json") << plan_json(p).dump(2) << "\n";
  {
    std::ofstream f(p.base / "jobs.txt");
    for (const auto& l : lines) f << l << "\n";
  }
  const std::string jobs_txt = shell_quote((p.base / "jobs.txt").string());
  std::ofstream s(p.base / "sweep.sbatch");
  s << "#!/bin/bash\n"
    << "# Slurm job array of the loopsim sweep of " << shell_quote(p.scene) << ": array task i runs line i of jobs.txt.\n";
  if (p.reference_run)
    s << "# Line 1 is the reference run. The other runs do not need it: only `loopsim sweep --collect` does, so it\n"
      << "# must have finished before the collect step, not before the other tasks. After the array, e.g.:\n";
  else
    s << "# After the array, e.g.:\n";
  s << "#   sbatch --dependency=afterany:<array job id> --wrap " << shell_quote(shell_quote(p.exe.string()) + " sweep --collect " + shell_quote(p.base.string())) << "\n"
    << "# (" << jobs << " jobs at once were planned for one machine; append %K to --array to throttle to K tasks.)\n"
    << "#SBATCH --job-name=loopsim-sweep\n"
    << "#SBATCH --array=1-" << lines.size() << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=1\n"
    << "#SBATCH --output=" << (p.base / "slurm-%A_%a.out").string() << "\n"
    << "set -euo pipefail\n"
    << "line=$(sed -n \"${SLURM_ARRAY_TASK_ID}p\" " << jobs_txt << ")\n"
    << "exec bash -c \"$line\"\n";
}

int sweep(const Options& o) {
  if (!o.collect.empty()) {
    if (!o.scene.empty() || !o.grid.empty() || o.plan_only || o.sample || !o.ranges.empty() || o.resume)
      throw BadInput("--collect builds the table from finished runs: give no SCENE, --grid, --sample, --range, --resume or --plan-only with it");
    return collect(o);
  }
  if (o.scene.empty()) throw BadInput("give a SCENE.yaml to sweep, or --collect DIR... to collect finished runs");
  const int jobs = o.jobs > 0 ? o.jobs : std::max(1u, std::thread::hardware_concurrency());
  if (o.resume && o.plan_only)
    throw BadInput("--resume runs the missing and failed runs here; for other machines, `--collect DIR` writes their commands to DIR/missing.txt");
  const Plan p = make_plan(o);
  // --resume: the same plan as the folder's, and only the runs without an ok summary.json.
  std::set<std::string> done;
  if (o.resume) {
    if (!fs::exists(p.base / "plan.json"))
      throw BadInput("--resume: " + (p.base / "plan.json").string() + " does not exist (no sweep to resume in this folder; check --out)");
    const Plan old = plan_from_json(p.base / "plan.json");
    auto same = [](const RunSpec& a, const RunSpec& b) { return a.id == b.id && a.settings == b.settings; };
    std::string why;
    if (old.scene != p.scene) why = "its scene is " + old.scene;
    else if (old.sets != p.sets) why = "its --set values are " + join(old.sets, " ");
    else if (old.runs.size() != p.runs.size()) why = "it has " + std::to_string(old.runs.size()) + " runs, this one " + std::to_string(p.runs.size());
    else if (old.reference_run.has_value() != p.reference_run.has_value() || (p.reference_run && !same(*old.reference_run, *p.reference_run)))
      why = "its reference run differs";
    for (size_t i = 0; why.empty() && i < p.runs.size(); ++i)
      if (!same(old.runs[i], p.runs[i])) why = "its run " + old.runs[i].id + " (" + join(old.runs[i].settings, " ") + ") differs from " + p.runs[i].id;
    if (!why.empty())
      throw BadInput("--resume: " + (p.base / "plan.json").string() + " is another plan (" + why +
                     "); resume with the arguments that made it, or choose another --out");
    std::vector<const RunSpec*> all;
    if (p.reference_run) all.push_back(&*p.reference_run);
    for (const auto& r : p.runs) all.push_back(&r);
    for (const RunSpec* r : all) {
      Row row;
      row.dir = r->dir;
      read_row(row);
      if (row.status == "ok") done.insert(r->id);
    }
  }
  write_plan_files(p, jobs);
  const size_t n = p.runs.size() + (p.reference_run ? 1 : 0);
  if (o.plan_only) {
    std::cout << "loopsim sweep " << p.scene << ": planned " << p.runs.size() << " runs" << (p.reference_run ? " and the reference run" : "")
              << " (" << n << " commands).\n"
              << "  errors against " << p.reference_description << ".\n";
    if (!p.step_note.empty()) std::cout << "  " << p.step_note << ".\n";
    std::cout << "  " << (p.base / "jobs.txt").string() << ": one command per line" << (p.reference_run ? " (the reference first)" : "") << "\n"
              << "  " << (p.base / "sweep.sbatch").string() << ": Slurm job array 1-" << n << "\n"
              << "  " << (p.base / "plan.json").string() << ": grid, ids and settings\n"
              << "  run them, e.g. `parallel --jobs " << jobs << " < " << (p.base / "jobs.txt").string() << "` or `sbatch "
              << (p.base / "sweep.sbatch").string() << "`, then `loopsim sweep --collect " << p.base.string() << "`.\n";
    return kExitOk;
  }
  std::vector<const RunSpec*> queue;
  if (p.reference_run && !done.count(p.reference_run->id)) queue.push_back(&*p.reference_run);  // first: usually the longest
  for (const auto& r : p.runs)
    if (!done.count(r.id)) queue.push_back(&r);
  if (o.resume) std::cerr << "sweep: resuming: " << done.size() << " runs done, " << queue.size() << " to run\n";
  std::cerr << "sweep: " << queue.size() << " runs, " << jobs << " at a time, in " << (p.base / "runs").string() << "/\n";
  if (p.reference_run) std::cerr << "sweep: no reference block in the scene: " << p.reference_description << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  install_stop_handlers();
  run_all(p, queue, jobs);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int rc = report(p, p.base);
  if (const int signo = stop_signal()) {  // the table of what finished is written; the rest: --resume
    std::cerr << SourceLocation{p.base.string(), 0}.prefix() << ": error: interrupted by " << stop_signal_name(signo)
              << "; the finished runs are in sweep.csv, `loopsim sweep --resume` with the same arguments runs the rest\n";
    return 128 + signo;
  }
  std::cout << "  sweep wall time " << fmt(wall, 3) << " s for " << queue.size() << " processes, " << jobs << " at a time.\n";
  return rc;
}

}  // namespace

std::function<int()> add_sweep(CLI::App& app) {
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Work-precision sweep: runs over a grid of settings, their errors and costs, the diagram and the Pareto front");
  cmd->add_option("scene", opts->scene, "Scene file (YAML)");
  cmd->add_option("--grid", opts->grid,
                  "KEY=V1,V2,... or, for numbers, KEY=HI:LO (every decade from HI down to LO, e.g. solver.tolerance=1e-3:1e-10); "
                  "repeatable, the runs are the Cartesian product")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--set", opts->sets, "Override a scene value in every run, e.g. --set duration=1 (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--reference-set", opts->reference_sets,
                  "Override a setting of the reference run made when the scene has no reference block, after its defaults "
                  "(e.g. --reference-set solver.integrator=rk4 --reference-set solver.step=1e-5 for a scene with corners in its input tables)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--sample", opts->sample, "N runs from a sampling design over the --range keys (with the --grid product at each point)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--range", opts->ranges, "KEY=LO:HI: a key the --sample design varies over [LO, HI] (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--design", opts->design,
                  "lhs (Latin hypercube, default), uniform (independent), normal (mean (LO+HI)/2, sd (HI-LO)/4, truncated to [LO, HI])");
  cmd->add_option("--seed", opts->seed, "Seed of the design (default 1): the same seed gives the same runs on any machine");
  cmd->add_option("--error-columns", opts->error_columns,
                  "COL1,COL2,...: the error per column (absolute, and relative to the column's range in the reference) in sweep.csv, "
                  "and one work-precision panel per column in its unit (without: one panel, the largest difference over every column)");
  cmd->add_flag("--resume", opts->resume, "Run only the runs of DIR/plan.json (same arguments) that have no ok summary.json: the missing and failed ones");
  cmd->add_option("--jobs", opts->jobs, "Runs at once (default: the number of cores)")->check(CLI::PositiveNumber);
  cmd->add_option("--out", opts->out, "Sweep folder (default out/<scene name>_sweep): runs/<id>/, sweep.csv, work_precision.png");
  cmd->add_flag("--plan-only", opts->plan_only,
                "Only write DIR/jobs.txt (for `parallel --jobs N < jobs.txt`), DIR/sweep.sbatch (a Slurm job array) and DIR/plan.json");
  cmd->add_option("--collect", opts->collect,
                  "Build sweep.csv, the diagram and the front from finished runs: a sweep folder (with plan.json), or run folders "
                  "(the one named 'reference' is the reference run)")
      ->expected(1, 1 << 20);
  cmd->footer(
      "Accuracy: " + std::string(kStepMapping) +
      ".\nErrors: the largest absolute difference from the scene's `reference` block (see loopsim run), or, when the scene has none, "
      "from a reference run made by the sweep with dopri5 and tolerance = projection_tolerance = min(1e-12, tightest tolerance / 1000), "
      "at least 1e-13, on the scene's first CSV output (points, else joints, channels, bodies).\n"
      "CPU times are each run's own (summary.json); with --jobs above the free cores they include contention.\n"
      "Exit codes: 0 done (failed runs are reported), 1 every run failed or the reference run did, 2 bad input.");
  return [opts] {
    try {
      return sweep(*opts);
    } catch (const BadInput& e) {
      const std::string m = e.what();
      std::cerr << (m.find(": error: ") != std::string::npos ? m : "loopsim sweep:0: error: " + m) << "\n";
      return kExitBadInput;
    }
  };
}

}  // namespace loopsim::cli
