#include "io/reference_error.hpp"

#include "io/csv_outputs.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace loopsim {

namespace {

namespace fs = std::filesystem;

std::string quote(const std::string& s) { return "'" + s + "'"; }

std::string num(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

// "a, b, c, ... (N columns)" for messages: the first few names.
std::string some_columns(const std::vector<std::string>& columns) {
  std::string s;
  const size_t n = std::min<size_t>(columns.size(), 12);
  for (size_t i = 0; i < n; ++i) s += (i ? ", " : "") + columns[i];
  if (columns.size() > n) s += ", ... (" + std::to_string(columns.size()) + " columns)";
  return s;
}

void trim(std::string& s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  s.erase(0, i);
}

// The run's value of column c at time t, linear between the rows around t. The caller has checked
// that t lies within the rows.
double interpolate(const CsvTable& run, int c, double t) {
  const auto& rows = run.rows;
  // First row with time > t.
  auto it = std::upper_bound(rows.begin(), rows.end(), t, [](double x, const std::vector<double>& r) { return x < r[0]; });
  if (it == rows.begin()) return rows.front()[c];
  if (it == rows.end()) return rows.back()[c];
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double dt = b[0] - a[0];
  if (!(dt > 0)) return b[c];
  const double s = (t - a[0]) / dt;
  return a[c] + s * (b[c] - a[c]);
}

// Slack at the ends of the run's rows: times are written with 16 digits.
bool within(const CsvTable& run, double t) {
  const double t0 = run.rows.front()[0], t1 = run.rows.back()[0];
  const double eps = 1e-9 * std::max({1.0, std::abs(t0), std::abs(t1)});
  return t >= t0 - eps && t <= t1 + eps;
}

struct Comparison {
  std::vector<double> times;                 // reference times
  std::vector<std::vector<double>> values;   // per reference row: the compared values
  std::vector<int> lines;                    // per row: line in the reference file (0: none)
  std::vector<std::string> columns;          // compared column names
  SourceLocation where;                      // for messages about the reference rows
};

ReferenceError compare(const Comparison& ref, const CsvTable& run, const std::string& output) {
  ReferenceError e;
  e.output = output;
  e.rows = ref.times.size();
  e.columns = ref.columns.size();
  std::vector<int> cols;
  for (const std::string& c : ref.columns) {
    const int k = run.column(c);
    if (k < 0)
      throw InputError({run.path, 1}, "no column " + quote(c) + " to compare with the reference; " +
                                          fs::path(run.path).filename().string() + " has " + some_columns(run.columns));
    cols.push_back(k);
  }
  bool have = false;
  for (const std::string& c : ref.columns) e.per_column.push_back({c, 0.0, std::numeric_limits<double>::quiet_NaN(), 0.0});
  std::vector<double> lo(cols.size(), std::numeric_limits<double>::infinity()), hi(cols.size(), -std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < ref.times.size(); ++i) {
    const double t = ref.times[i];
    if (!within(run, t)) {
      SourceLocation at = ref.where;
      if (ref.lines[i] > 0) at.line = ref.lines[i];
      throw InputError(at, "reference time t = " + num(t) + " s is outside the run's rows (t = " + num(run.rows.front()[0]) +
                               " to " + num(run.rows.back()[0]) + " s in " + run.path + ")");
    }
    for (size_t j = 0; j < cols.size(); ++j) {
      const double r = ref.values[i][j];
      const double v = interpolate(run, cols[j], t);
      const double d = std::abs(v - r);
      ColumnError& ce = e.per_column[j];
      lo[j] = std::min(lo[j], r), hi[j] = std::max(hi[j], r);
      if (!std::isnan(ce.max_abs) && (std::isnan(d) || std::isnan(ce.worst_t) || d > ce.max_abs)) ce.max_abs = d, ce.worst_t = t;
      if (std::isnan(e.max_abs)) continue;  // the first NaN stays the answer
      if (std::isnan(d) || !have || d > e.max_abs) {
        e.max_abs = d;
        e.worst_column = ref.columns[j];
        e.worst_t = t;
        e.run_value = v;
        e.reference_value = r;
        have = true;
      }
    }
  }
  for (size_t j = 0; j < cols.size(); ++j) e.per_column[j].reference_range = hi[j] > lo[j] ? hi[j] - lo[j] : 0.0;
  return e;
}

fs::path output_csv(const std::string& run_dir, const std::string& output) { return fs::path(run_dir) / (output + ".csv"); }

}  // namespace

int CsvTable::column(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

CsvTable read_csv_table(const std::string& path, const std::string& what) {
  CsvTable t;
  t.path = path;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError({path, 0}, "cannot read " + what + ": no such file");
  std::ifstream in(path);
  if (!in) throw InputError({path, 0}, "cannot read " + what + ": " + std::strerror(errno));
  std::string line;
  int n = 0;
  // Header: the first line that is not empty or a comment.
  while (std::getline(in, line)) {
    ++n;
    trim(line);
    if (!line.empty() && line[0] != '#') break;
    line.clear();
  }
  if (line.empty()) throw InputError({path, n}, what + " has no header row");
  for (std::string c : csv_split(line)) {  // names with commas or quotes are quoted (RFC 4180)
    trim(c);
    t.columns.push_back(c);
  }
  if (t.columns.empty() || t.columns[0] != "t")
    throw InputError({path, n}, what + ": the header must start with the column 't' (it starts with " +
                                    quote(t.columns.empty() ? "" : t.columns[0]) + ")");
  while (std::getline(in, line)) {
    ++n;
    trim(line);
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> row;
    row.reserve(t.columns.size());
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) {
      trim(c);
      char* end = nullptr;
      const double x = std::strtod(c.c_str(), &end);
      if (c.empty() || end == c.c_str() || *end != '\0')
        throw InputError({path, n}, what + ": " + quote(c) + " in column " +
                                        quote(row.size() < t.columns.size() ? t.columns[row.size()] : std::to_string(row.size() + 1)) +
                                        " is not a number");
      row.push_back(x);
    }
    if (row.size() != t.columns.size())
      throw InputError({path, n}, what + ": the row has " + std::to_string(row.size()) + " values for " +
                                      std::to_string(t.columns.size()) + " columns");
    if (!t.rows.empty() && row[0] < t.rows.back()[0])
      throw InputError({path, n}, what + ": t = " + num(row[0]) + " is before the previous row's t = " + num(t.rows.back()[0]));
    t.rows.push_back(std::move(row));
    t.lines.push_back(n);
  }
  if (t.rows.empty()) throw InputError({path, n}, what + " has no rows");
  return t;
}

ReferenceError compare_with_reference(const ReferenceSettings& reference, const std::string& run_dir) {
  Comparison ref;
  ref.columns = reference.columns;
  ref.where = reference.where;
  std::string source = reference.source;
  if (!reference.file.empty()) {
    const CsvTable file = read_csv_table(reference.file, "the reference file");
    std::vector<int> cols;
    for (const std::string& c : reference.columns) {
      const int k = file.column(c);
      if (k < 0)
        throw InputError({reference.file, 1}, "no column " + quote(c) + " (named in reference.columns); the file has " +
                                                  some_columns(file.columns));
      cols.push_back(k);
    }
    for (const auto& row : file.rows) {
      ref.times.push_back(row[0]);
      std::vector<double> v;
      for (int k : cols) v.push_back(row[k]);
      ref.values.push_back(std::move(v));
    }
    ref.lines = file.lines;
    ref.where = {reference.file, 0};
    if (source.empty()) source = "reference file " + reference.file;
  } else {
    for (const auto& row : reference.values) {
      if (row.size() != reference.columns.size() + 1)
        throw InputError(reference.where, "reference row of " + std::to_string(row.size()) + " values for t and " +
                                              std::to_string(reference.columns.size()) + " columns");
      ref.times.push_back(row[0]);
      ref.values.emplace_back(row.begin() + 1, row.end());
      ref.lines.push_back(0);
    }
    if (ref.times.empty()) throw InputError(reference.where, "the reference has no rows");
    if (source.empty()) source = "inline reference values" + (reference.where.file.empty() ? std::string() : " of " + reference.where.prefix());
  }
  const CsvTable run = read_csv_table(output_csv(run_dir, reference.output).string(), "the run's " + reference.output + ".csv");
  ReferenceError e = compare(ref, run, reference.output);
  e.source = source;
  return e;
}

ReferenceError compare_runs(const std::string& run_dir, const std::string& reference_run_dir, const std::string& output) {
  const CsvTable reference = read_csv_table(output_csv(reference_run_dir, output).string(), "the reference run's " + output + ".csv");
  const CsvTable run = read_csv_table(output_csv(run_dir, output).string(), "the run's " + output + ".csv");
  Comparison ref;
  std::vector<int> cols;
  for (size_t k = 1; k < reference.columns.size(); ++k)
    if (run.column(reference.columns[k]) >= 0) {
      ref.columns.push_back(reference.columns[k]);
      cols.push_back(static_cast<int>(k));
    }
  if (ref.columns.empty())
    throw InputError({run.path, 1}, "no column in common with the reference run's " + reference.path + " (besides t)");
  for (const auto& row : reference.rows) {
    ref.times.push_back(row[0]);
    std::vector<double> v;
    for (int k : cols) v.push_back(row[k]);
    ref.values.push_back(std::move(v));
  }
  ref.lines = reference.lines;
  ref.where = {reference.path, 0};
  ReferenceError e = compare(ref, run, output);
  e.source = "reference run " + reference_run_dir;
  return e;
}

}  // namespace loopsim
