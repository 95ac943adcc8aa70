// The text forms the sweep writes numbers and lists in: the printed table's short figures (fmt),
// the CSVs' full ones (full, integer) and quoted fields (csv_field), and lists joined by a
// separator. Shared by the sweep's stages and the loopsim sweep command line, so that a figure
// reads the same in the table, the CSV and the messages.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace loopsim::sweep {

// %.<precision>g; "-" for NaN, "inf" / "-inf".
inline std::string fmt(double x, int precision = 3) {
  if (!std::isfinite(x)) return std::isnan(x) ? "-" : (x > 0 ? "inf" : "-inf");
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", precision, x);
  return b;
}

inline std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

// A CSV field: quoted (with "" for ") when it holds a comma, a quote or a line break.
inline std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

// A CSV number: %.10g, empty for NaN.
inline std::string full(double x) {
  if (std::isnan(x)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}

// A count: empty when unknown (negative).
inline std::string integer(long x) { return x < 0 ? "" : std::to_string(x); }

}  // namespace loopsim::sweep
