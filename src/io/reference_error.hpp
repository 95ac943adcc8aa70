// How far a run's outputs are from a reference: the scene's `reference` block (published or
// closed-form values, inline or from a CSV file), or another run (a much tighter one, for the
// work-precision diagrams of `loopsim sweep`).
//
// Both measure the largest absolute difference over the reference's rows and compared columns,
// with the run's CSV interpolated linearly in t between its rows (outputs are written on their own
// clock, so a reference time between two rows is allowed; a time outside the rows is an error).
// Columns keep their units: the error of a points.csv comparison is in metres and m/s, whichever
// is larger. A NaN in a compared value makes the error NaN (named with its column and time).
//
// Every problem — an unreadable or malformed CSV, a compared column the run or the reference file
// does not have, a reference time outside the run — throws InputError with one line naming the
// file (and its line when there is one) and the column.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "model/scene.hpp"

namespace loopsim {

// A CSV as loopsim writes it: one header row, then rows of numbers (first column t).
struct CsvTable {
  std::string path;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::vector<int> lines;                // 1-based file line of each row

  // Index of a column, or -1.
  int column(const std::string& name) const;
};

// Reads path; throws InputError (no file, no header, a row of the wrong length, a cell that is
// not a number). `what` says what the file is for the messages ("the run's output").
CsvTable read_csv_table(const std::string& path, const std::string& what = "CSV file");

// One compared column: its largest |run - reference| and the range (max - min) of the reference
// values in it, the scale for a relative error (0 for a constant column).
struct ColumnError {
  std::string column;
  double max_abs = 0.0;
  double worst_t = std::numeric_limits<double>::quiet_NaN();
  double reference_range = 0.0;
};

struct ReferenceError {
  double max_abs = 0.0;                  // largest |run - reference| (NaN when a value is NaN)
  std::string worst_column;              // where it is reached
  double worst_t = std::numeric_limits<double>::quiet_NaN();
  double run_value = std::numeric_limits<double>::quiet_NaN();        // at worst_t
  double reference_value = std::numeric_limits<double>::quiet_NaN();  // at worst_t
  std::string output;                    // bodies | joints | points | channels
  std::string source;                    // where the reference numbers come from
  std::size_t rows = 0;                  // reference rows compared
  std::size_t columns = 0;               // columns compared
  std::vector<ColumnError> per_column;   // in the order compared
};

// The run in run_dir (run_dir/<reference.output>.csv) against the reference block.
ReferenceError compare_with_reference(const ReferenceSettings& reference, const std::string& run_dir);

// run_dir/<output>.csv against reference_run_dir/<output>.csv: every column both have (except t),
// at the reference run's times.
ReferenceError compare_runs(const std::string& run_dir, const std::string& reference_run_dir, const std::string& output);

}  // namespace loopsim
