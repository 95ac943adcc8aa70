// sweep_sensitivity: the sensitivity summary of a parameter study — for each metric (the ISO 7401
// figures, the error, the largest position violation, the steps) a linear least-squares fit over
// the ok runs, y = b0 + sum_k b_k u_k with u_k each numeric input that varies scaled to [0, 1]
// over its sampled range, so that b_k is the metric's change from the low to the high end of
// input k with the others held (exact for a linear response; R^2 says how linear it is). Written
// as sensitivity.csv, a printed table and sensitivity.png (the metrics the inputs move most).
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "app/sweep_collect.hpp"
#include "app/sweep_plan.hpp"

namespace loopsim::sweep {

struct SensitivityFit {
  std::string metric;
  std::vector<double> effect;  // per input: change of the metric over the input's sampled range
  double mean = Row::NaN, r2 = Row::NaN;
  size_t runs = 0;
};

struct Sensitivity {
  std::vector<std::string> inputs;  // the plan's inputs that are numeric in every ok run and vary
  std::vector<double> lo, hi;       // their sampled ranges
  std::vector<const Row*> ok;       // the ok rows
  std::vector<SensitivityFit> fits; // the metrics with enough runs that change
};

// The fits over the rows (none when no input varies).
Sensitivity fit_sensitivity(const Plan& p, const Collected& c);

// Removes dir/sensitivity.csv and .png, then, when there are fits, writes sensitivity.csv, prints
// the table on `out` and draws sensitivity.png. Returns the report's line about the files ("" when
// no fit).
std::string write_sensitivity(const Plan& p, const Collected& c, const std::filesystem::path& dir, std::ostream& out);

}  // namespace loopsim::sweep
