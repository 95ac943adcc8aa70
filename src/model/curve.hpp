// A force law of one scalar, as vehicle data sheets give them: a polynomial without a constant
// term, F(x) = c₁x + c₂x² + …, or a table of (x, F) rows, linear between rows and extended
// beyond the first and last rows along their end segments. Its integral from 0 (the potential of
// a spring law) is exact for both.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace loopsim {

struct Curve {
  enum class Kind { None, Polynomial, Table } kind = Kind::None;
  std::vector<double> c;     // polynomial: c[0]·x + c[1]·x² + …
  std::vector<double> x, y;  // table: strictly increasing x, at least 2 rows

  bool empty() const { return kind == Kind::None; }

  double value(double s) const {
    if (kind == Kind::Polynomial) {
      double f = 0.0;
      for (size_t i = c.size(); i-- > 0;) f = (f + c[i]) * s;  // Horner: ((c_n s + …) + c₁) s
      return f;
    }
    if (kind == Kind::Table) {
      const size_t k = segment(s);
      return y[k] + slope(k) * (s - x[k]);
    }
    return 0.0;
  }

  double derivative(double s) const {
    if (kind == Kind::Polynomial) {
      double d = 0.0;
      for (size_t i = c.size(); i-- > 0;) d = d * s + static_cast<double>(i + 1) * c[i];
      return d;
    }
    if (kind == Kind::Table) return slope(segment(s));
    return 0.0;
  }

  // ∫₀ˢ F: Σ cᵢ sⁱ⁺¹/(i+1), or the trapezoids of the table (exact for a piecewise-linear F).
  double integral(double s) const {
    if (kind == Kind::Polynomial) {
      double v = 0.0;
      for (size_t i = c.size(); i-- > 0;) v = (v + c[i] / static_cast<double>(i + 2)) * s;
      return v * s;
    }
    if (kind == Kind::Table) return from_first(s) - from_first(0.0);
    return 0.0;
  }

 private:
  size_t segment(double s) const {  // the row k of the segment [x_k, x_{k+1}] used at s
    const auto it = std::upper_bound(x.begin(), x.end(), s);
    const size_t k = it == x.begin() ? 0 : static_cast<size_t>(it - x.begin()) - 1;
    return std::min(k, x.size() - 2);
  }
  double slope(size_t k) const { return (y[k + 1] - y[k]) / (x[k + 1] - x[k]); }
  // ∫ from x₀ to s of the extended piecewise-linear F.
  double from_first(double s) const {
    const size_t k = segment(s);
    double v = 0.0;
    for (size_t i = 0; i < k; ++i) v += 0.5 * (y[i] + y[i + 1]) * (x[i + 1] - x[i]);
    const double fs = y[k] + slope(k) * (s - x[k]);
    return v + 0.5 * (y[k] + fs) * (s - x[k]);
  }
};

}  // namespace loopsim
