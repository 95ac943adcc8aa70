#include "vehicle/iso7401.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace loopsim {

namespace {

// y at time x in [t[k−1], t[k]] (k ≥ 1), linear.
double lerp_at(const std::vector<double>& t, const std::vector<double>& y, size_t k, double x) {
  const double s = (x - t[k - 1]) / (t[k] - t[k - 1]);
  return y[k - 1] + s * (y[k] - y[k - 1]);
}

// Linear interpolation of y at x, t[0] ≤ x ≤ t.back().
double interp(const std::vector<double>& t, const std::vector<double>& y, double x) {
  if (x <= t.front()) return y.front();
  if (x >= t.back()) return y.back();
  const size_t k = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), x) - t.begin());
  return lerp_at(t, y, k, x);
}

void add_note(std::string& note, const std::string& why) {
  if (!note.empty()) note += "; ";
  note += why;
}

}  // namespace

StepResponseMetrics step_response_metrics(const std::vector<double>& t, const std::vector<double>& input,
                                          const std::vector<double>& response, double steady_window,
                                          double settle_tolerance) {
  const size_t n = t.size();
  if (input.size() != n || response.size() != n)
    throw std::invalid_argument("step_response_metrics: t, input and response have " + std::to_string(n) + ", " +
                                std::to_string(input.size()) + " and " + std::to_string(response.size()) +
                                " samples");
  if (n < 3) {  // a run shorter than two output intervals: a valid record, too short to measure
    StepResponseMetrics m;
    m.note = "the record has " + std::to_string(n) + " sample" + (n == 1 ? "" : "s") + "; the metrics need at least 3";
    return m;
  }
  for (size_t k = 1; k < n; ++k)
    if (!(t[k] > t[k - 1]))
      throw std::invalid_argument("step_response_metrics: t is not strictly increasing at sample " + std::to_string(k));
  if (!(steady_window > 0.0)) throw std::invalid_argument("step_response_metrics: steady_window must be > 0");
  if (!(settle_tolerance >= 0.0)) throw std::invalid_argument("step_response_metrics: settle_tolerance must be ≥ 0");

  StepResponseMetrics m;

  // t50: first crossing of half the input's change.
  const double du = input.back() - input.front();
  if (du == 0.0 || !std::isfinite(du)) {
    add_note(m.note, "the input has no step (final value equals initial value)");
  } else {
    const double sgn = du > 0.0 ? 1.0 : -1.0, half = 0.5 * std::abs(du);
    for (size_t k = 1; k < n; ++k) {
      const double e1 = sgn * (input[k] - input.front());
      if (e1 >= half) {
        const double e0 = sgn * (input[k - 1] - input.front());
        m.t50 = t[k - 1] + (half - e0) / (e1 - e0) * (t[k] - t[k - 1]);  // e0 < half ≤ e1
        break;
      }
    }
  }

  // Steady state: time average over [t_N − W, t_N].
  const double ts = t.back() - steady_window;
  if (ts < t.front()) {
    add_note(m.note, "record shorter than the steady window");
  } else if (std::isfinite(m.t50) && ts < m.t50) {
    add_note(m.note, "record too short: the steady window begins before t50");
  } else {
    const size_t k0 = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), ts) - t.begin());  // first t > ts
    double prev_t = ts, prev_y = interp(t, response, ts), integral = 0.0;
    double lo = prev_y, hi = prev_y;
    for (size_t k = k0; k < n; ++k) {
      integral += 0.5 * (prev_y + response[k]) * (t[k] - prev_t);
      prev_t = t[k];
      prev_y = response[k];
      lo = std::min(lo, prev_y);
      hi = std::max(hi, prev_y);
    }
    m.steady_state = integral / steady_window;
    if (m.steady_state == 0.0) {
      add_note(m.note, "zero steady state");
    } else {
      m.settled = hi - lo < settle_tolerance * std::abs(m.steady_state);
      if (!m.settled) add_note(m.note, "not settled: the response varies by more than the tolerance in the steady window");
    }
  }

  if (!std::isfinite(m.t50) || !std::isfinite(m.steady_state) || m.steady_state == 0.0) {
    if (std::isfinite(m.t50) && std::isfinite(m.steady_state))
      add_note(m.note, "no response time, peak or overshoot without a nonzero steady state");
    return m;
  }

  const double s = m.steady_state > 0.0 ? 1.0 : -1.0, target = 0.9 * std::abs(m.steady_state);
  const size_t k50 = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), m.t50) - t.begin());  // first t > t50
  const double y50 = interp(t, response, m.t50);

  // Response time: first time after t50 at which s·y reaches 90 % of |y_ss|.
  if (s * y50 >= target) {
    m.response_time = 0.0;
  } else {
    double prev_t = m.t50, prev_e = s * y50;
    for (size_t k = k50; k < n; ++k) {
      const double e = s * response[k];
      if (e >= target) {
        m.response_time = prev_t + (target - prev_e) / (e - prev_e) * (t[k] - prev_t) - m.t50;
        break;
      }
      prev_t = t[k];
      prev_e = e;
    }
    if (!std::isfinite(m.response_time)) add_note(m.note, "the response never reaches 90 % of its steady state");
  }

  // Peak after t50, refined by a parabola through the largest sample and its neighbours.
  double peak_t = m.t50, peak_e = s * y50;
  size_t ipk = n;  // index of the largest sample, n when the peak is the value at t50
  for (size_t k = k50; k < n; ++k)
    if (s * response[k] > peak_e) {
      peak_e = s * response[k];
      peak_t = t[k];
      ipk = k;
    }
  if (ipk < n && ipk > k50 && ipk + 1 < n) {
    const double d1 = t[ipk] - t[ipk - 1], d2 = t[ipk + 1] - t[ipk];
    const double s1 = s * (response[ipk] - response[ipk - 1]) / d1, s2 = s * (response[ipk + 1] - response[ipk]) / d2;
    const double a = (s2 - s1) / (d1 + d2);         // e ≈ e_i + b(τ − t_i) + a(τ − t_i)²
    const double b = (s1 * d2 + s2 * d1) / (d1 + d2);
    if (a < 0.0) {
      const double dt = std::clamp(-b / (2.0 * a), -d1, d2);
      peak_t = t[ipk] + dt;
      peak_e = std::max(peak_e, s * response[ipk] + b * dt + a * dt * dt);
    }
  }
  m.peak_value = s * peak_e;
  m.peak_time = peak_t - m.t50;
  m.overshoot = std::max(0.0, (peak_e - std::abs(m.steady_state)) / std::abs(m.steady_state));
  return m;
}

}  // namespace loopsim
