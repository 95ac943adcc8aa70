// sweep_plan: the grid, the sampling designs, their product as runs, the reference, plan.json and
// each run's command line (see sweep_plan.hpp).
#include "app/sweep_plan.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <numbers>
#include <set>
#include <sstream>

#include "app/sweep_text.hpp"
#include "common/error.hpp"
#include "parse/scene_yaml.hpp"
#include "parse/urdf.hpp"
#include "sim/load.hpp"
#include "vehicle/vehicle_channels.hpp"

namespace loopsim::sweep {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

// ---------------------------------------------------------------------------------------------
// The grid

// A strictly positive finite number, or nullopt.
static std::optional<double> positive_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (*end != '\0' || !std::isfinite(x) || !(x > 0)) return std::nullopt;
  return x;
}

// "1e-03", "3e-05", "2.5e-07": a value of a log range, written without rounding noise.
static std::string decade_text(double mantissa, int exponent) {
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

static std::string step_text(double h) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", h);
  return b;
}

static std::string sanitize(const std::string& s) {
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

namespace {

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

}  // namespace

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
static std::string sample_text(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}


// ---------------------------------------------------------------------------------------------
// The plan: what runs, where, with which settings

const char* const kStepMapping =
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
static Scene parse_with(const PlanRequest& o, const std::vector<std::string>& more, const std::string& culprit) {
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

std::vector<std::string> parse_error_columns(const std::string& text) {
  std::vector<std::string> cols;
  if (text.empty()) return cols;
  std::stringstream split(text);
  for (std::string c; std::getline(split, c, ',');) {
    if (c.empty()) throw BadInput("--error-columns '" + text + "': an empty column name");
    if (std::find(cols.begin(), cols.end(), c) == cols.end()) cols.push_back(c);
  }
  return cols;
}

Plan make_plan(const PlanRequest& o) {
  Plan p;
  p.exe = o.executable;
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
    const std::string method = base.solver.method == Method::Lp ? "lp" : "mlp";  // the projecting methods; mlp for the others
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
  p.error_columns = parse_error_columns(o.error_columns);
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

std::string plan_difference(const Plan& old, const Plan& p) {
  auto same = [](const RunSpec& a, const RunSpec& b) { return a.id == b.id && a.settings == b.settings; };
  std::string why;
  if (old.scene != p.scene) why = "its scene is " + old.scene;
  else if (old.sets != p.sets) why = "its --set values are " + join(old.sets, " ");
  else if (old.runs.size() != p.runs.size()) why = "it has " + std::to_string(old.runs.size()) + " runs, this one " + std::to_string(p.runs.size());
  else if (old.reference_run.has_value() != p.reference_run.has_value() || (p.reference_run && !same(*old.reference_run, *p.reference_run)))
    why = "its reference run differs";
  for (size_t i = 0; why.empty() && i < p.runs.size(); ++i)
    if (!same(old.runs[i], p.runs[i])) why = "its run " + old.runs[i].id + " (" + join(old.runs[i].settings, " ") + ") differs from " + p.runs[i].id;
  return why;
}

}  // namespace loopsim::sweep
