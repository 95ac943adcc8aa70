// sweep_plan: what a work-precision sweep or parameter study runs — the grid axes (KEY=V1,V2,...
// or a decade range KEY=HI:LO), the sampling designs over --range keys (Latin hypercube, uniform,
// truncated normal, from a generator written out so that a seed gives the same runs everywhere),
// their Cartesian product as run folders runs/<id>/ with each run's --set values, the fixed-step
// integrators' steps mapped from a tolerance grid, the reference the errors are measured against,
// and each run's `loopsim run` command line. plan.json is the plan written out and read back
// (--collect, --resume). Every value is checked on the scene while planning: bad input is one
// BadInput error naming the --grid / --range / --set that caused it, before any run starts.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/scene.hpp"

namespace loopsim::sweep {

// Bad input to the sweep (the command line, the scene, a plan or run folder): one line for the
// user. A message without "FILE:LINE: error: " in it is the command line's ("loopsim sweep:0").
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline const std::string kTolerance = "solver.tolerance";
inline const std::string kStep = "solver.step";

// How the fixed-step integrators get their steps from a tolerance grid (the CLI's help says it too).
extern const char* const kStepMapping;

using loopsim::is_fixed_step;
inline bool is_fixed_step(const std::string& integrator) {
  const auto k = integrator_from_name(integrator);
  return k && loopsim::is_fixed_step(*k);
}

// One --grid axis: a key and its values, as --set values.
struct GridAxis {
  std::string key;
  std::vector<std::string> values;
};

// KEY=V1,V2,... (commas inside [] or {} belong to a value) or KEY=HI:LO (every decade from HI down
// to LO, "1e-03", "1e-04", ...). solver.tolerance and solver.step values must be positive numbers.
GridAxis parse_grid(const std::string& text);

// The steps of the fixed-step integrators for the tolerance of rank `rank` (0 = loosest) of a
// tolerance grid without a solver.step grid: 1e-2, 5e-3, 2e-3, 1e-3, 5e-4, ... s.
double mapped_step(size_t rank);

// One --range KEY=LO:HI of a sampling design.
struct SampleRange {
  std::string key;
  double lo = 0, hi = 0;
};

SampleRange parse_range(const std::string& text);

// n points, one value per range each, in [lo, hi]; design "lhs", "uniform" or "normal".
std::vector<std::vector<double>> sample_design(const std::vector<SampleRange>& ranges, int n, const std::string& design, std::uint64_t seed);

// What to plan: the scene, the fixed --set values, the grid and the design.
struct PlanRequest {
  std::string scene;
  std::string executable;                   // the loopsim the runs are made with (absolute)
  std::vector<std::string> sets;            // --set KEY=V: every run, before its own settings
  std::vector<std::string> grid;            // --grid texts
  std::vector<std::string> reference_sets;  // --reference-set: the reference run's settings
  int sample = 0;                           // --sample N: N design points over the --range keys
  std::vector<std::string> ranges;          // --range KEY=LO:HI
  std::string design = "lhs";               // lhs | uniform | normal
  std::uint64_t seed = 1;
  std::string error_columns;                // comma-separated: per-column errors and one diagram panel each
  std::string out;                          // the sweep folder; empty: out/<scene name>_sweep
};

// One run of the plan.
struct RunSpec {
  std::string id;
  std::filesystem::path dir;                  // absolute
  std::vector<std::string> settings;          // the grid's --set values (after the fixed ones)
  std::map<std::string, std::string> values;  // column -> value ("" = not set for this run)
};

struct Plan {
  std::filesystem::path base;                // DIR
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
  std::filesystem::path exe;
  nlohmann::ordered_json sample;             // the design (--sample), or null
  std::vector<std::string> inputs;           // the columns the runs' inputs are in (sample keys, then grid keys)
  std::vector<std::string> error_columns;    // --error-columns: per-column errors and diagram panels
};

// The plan of a request, every setting checked on the scene (and model overrides on the model).
// Throws BadInput.
Plan make_plan(const PlanRequest& request);

// --error-columns COL1,COL2,...: the names, each once. Throws BadInput on an empty name.
std::vector<std::string> parse_error_columns(const std::string& text);

// plan.json and back; the run folders are stored relative to the plan's folder.
nlohmann::ordered_json plan_json(const Plan& p);
Plan plan_from_json(const std::filesystem::path& file);

// Why `other` (plan.json of the folder) is not the plan `p` ("" when they are the same runs):
// --resume refuses to mix two plans in one folder.
std::string plan_difference(const Plan& other, const Plan& p);

// The first CSV output of a scene: points, then joints, channels, bodies ("" when none).
std::string first_csv_output(const Scene& s);

// The `loopsim run` arguments of a run (argv[0] is the plan's executable).
std::vector<std::string> run_argv(const Plan& p, const RunSpec& r);

// A shell word in single quotes; BadInput for a control character (a line of jobs.txt cannot hold it).
std::string shell_quote(const std::string& s);

// The run as one shell command line: a fresh folder, the run, its output in log.txt.
std::string job_line(const Plan& p, const RunSpec& r);

}  // namespace loopsim::sweep
