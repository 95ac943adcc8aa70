// sweep_report: the collected rows as the sweep's results — sweep.csv (settings, status, error,
// costs, per-column errors, ISO 7401 figures), the printed table, the Pareto front (for each
// decade of accuracy the cheapest run by CPU time reaching it; pareto.csv), the work-precision
// diagram (CPU time against error, log-log, one series per setting other than the accuracy),
// the sensitivity summary of a parameter study (sweep_sensitivity), and missing.txt (the
// commands of the runs not done or failed). report_sweep is all of it for one sweep folder, with
// the exit status loopsim sweep gives it.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "app/sweep_collect.hpp"
#include "app/sweep_plan.hpp"

namespace loopsim::sweep {

// sweep.csv: one line per row. Throws std::runtime_error when it cannot be written.
void write_sweep_csv(const Plan& p, const Collected& c, const std::filesystem::path& path);

// The printed table: a header, one line per row, then the message of each row not ok.
void print_table(const Plan& p, const Collected& c, std::ostream& out);

// The Pareto front over the ok rows with a finite error and CPU time: for each decade 10^k of
// accuracy, from the worst error's decade (at most 10^-1 when every error is below it) down to the
// best's, the row with the least CPU time among those with error <= 10^k.
struct ParetoPoint {
  int exponent = 0;  // the level is 10^exponent
  const Row* run = nullptr;
};
struct ParetoFront {
  bool measured = false;  // some row has an error to rank (else no front at all)
  std::vector<ParetoPoint> points;  // loosest level first
};
ParetoFront pareto_front(const std::vector<Row>& rows);

// The front printed (under its heading) and written to `csv` (level,id,cpu_time_s,error,settings).
void print_pareto(const Plan& p, const ParetoFront& front, std::ostream& out, const std::filesystem::path& csv);

// work_precision.png; returns the report's line about it ("  diagram: PATH", or why not written).
std::string write_work_precision_diagram(const Plan& p, const Collected& c, const std::filesystem::path& path);

// The unit of an output column from its name ("_deg_s": deg/s, ".x": m, ...; else "its unit").
std::string unit_of(const std::string& column);

// The runs' settings (column=value for the columns set), or "scene settings".
std::string settings_of(const Plan& p, const Row& r);

// What collecting a sweep folder gave.
struct SweepReport {
  std::string error;    // the one line for stderr when failed ("loopsim sweep:0: error: ...")
  bool failed = false;  // every run failed, runs are missing, or the reference run did not succeed
  Collected collected;
};

// Collects the plan's runs; writes sweep.csv, work_precision.png, pareto.csv and the sensitivity
// files into out_dir, then the report (counts, reference, table, front, files: what loopsim sweep
// prints on stdout) on `text` in one piece, then missing.txt. Throws BadInput, before writing
// anything, for an --error-columns name no run compared.
SweepReport report_sweep(const Plan& p, const std::filesystem::path& out_dir, std::ostream& text);

}  // namespace loopsim::sweep
