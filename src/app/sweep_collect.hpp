// sweep_collect: the sweep's runs read back from their folders into rows — each run's
// summary.json (through RunSummary) gives its status, costs and ISO 7401 figures; its error is
// measured against the scene's reference block (from summary.json, or compared here for an older
// run folder) or against the plan's reference run (compare_runs on the reference output). A
// folder without summary.json is "missing", one whose summary says "running" or "interrupted" is
// "failed" as not finished. Also the plans of a --collect: plan.json, or a plan inferred from bare
// run folders (the grid keys being the overrides that differ between them), and which runs a
// --resume can skip.
#pragma once

#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "app/run_summary.hpp"
#include "app/sweep_plan.hpp"
#include "io/reference_error.hpp"

namespace loopsim::sweep {

// One run of the table.
struct Row {
  static constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
  std::string id;
  std::filesystem::path dir;
  std::map<std::string, std::string> values;
  std::string status = "missing";  // ok | failed | error | missing
  double error = NaN;
  std::string worst_column;  // where the error is reached
  double worst_t = NaN;
  std::string error_source;
  std::string message;
  double wall = NaN, cpu = NaN, max_pi = NaN;
  long steps = -1, rhs = -1, factorizations = -1, projection_iterations = -1;
  std::string method, integrator;
  double tolerance = NaN, step = NaN;
  std::string series;
  double accuracy = NaN;  // tolerance (adaptive) or step (fixed): larger is looser
  std::vector<std::pair<std::string, double>> metrics;  // ISO 7401 figures (summary.json), in its order
  std::vector<ColumnError> column_errors;               // per compared column
};

// The row's error in one compared column, or nullptr.
const ColumnError* column_error(const Row& r, const std::string& column);
// The row's metric `name` (an ISO 7401 figure), or NaN.
double metric(const Row& r, const std::string& name);

// Fills a row (its dir set) from its run folder's summary.json: status, message, costs and
// metrics; not the error.
void read_row(Row& row);

struct Collected {
  std::vector<Row> rows;                  // the plan's runs, in its order
  std::vector<std::string> metric_names;  // union of the rows' metrics, in order of appearance
  std::string reference_note;             // what the errors are measured against
  bool reference_ok = true;               // false: the reference run is not ok (no error measured)
};

// Every run of the plan with its error.
Collected collect_rows(const Plan& p);

// The plan of bare run folders (--collect without plan.json): the settings from each
// summary.json's overrides, the grid keys those that differ between the runs; a folder named
// "reference" is the reference run. Throws BadInput when there is no run folder.
Plan plan_from_run_dirs(const std::vector<std::filesystem::path>& dirs);

// What `loopsim sweep --collect ARGS... [--error-columns C] [--out DIR]` collects and where the
// table goes.
struct CollectTarget {
  Plan plan;
  std::filesystem::path out_dir;
};
// Each argument a sweep folder (plan.json; collected alone), a sweep folder without a plan
// (runs/*) or a run folder. Throws BadInput.
CollectTarget plan_for_collect(const std::vector<std::string>& folders, const std::string& error_columns, const std::string& out);

// --resume: the ids of the runs of `p` (and its reference run) that already have an ok
// summary.json. Throws BadInput when p.base has no plan.json or another plan.
std::set<std::string> runs_done_for_resume(const Plan& p);

}  // namespace loopsim::sweep
