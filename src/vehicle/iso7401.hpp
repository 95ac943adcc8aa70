// ISO 7401 step-steer metrics of a sampled response (yaw rate, lateral acceleration, roll angle)
// to a steering step: pure functions of time series, no model.
//
// Given samples t_k (strictly increasing), the input u_k (steering angle) and the response y_k:
//   Δu = u_N − u_0 (the input may start nonzero; only its change counts, of either sign);
//   t50: the first time u(t) − u_0 reaches Δu/2, linearly interpolated between samples;
//   y_ss = (1/W)∫ y dt over [t_N − W, t_N] (W = steady_window; trapezoidal rule, y interpolated
//          at the window's start), the steady-state response; s = sign y_ss;
//   response_time = t90 − t50, t90 the first time ≥ t50 at which s·y reaches 0.9·|y_ss|
//          (interpolated; 0 if it is already there at t50);
//   peak = max over t ≥ t50 of s·y, refined by the vertex of the parabola through the largest
//          sample and its two neighbours when both lie after t50; peak_value is the response
//          there (signed, like y_ss), peak_time its time from t50;
//   overshoot = (peak_value − y_ss)/y_ss ≥ 0;
//   settled: max − min of y over the steady window < settle_tolerance·|y_ss| — whether the record
//          has reached a steady state at all, without which y_ss and the ratios mean little.
// Times before t50 never count, and the steady window must begin at or after t50 (otherwise the
// record is too short and y_ss is NaN). Every NaN has its reason in `note`.
#pragma once

#include <limits>
#include <string>
#include <vector>

namespace loopsim {

struct StepResponseMetrics {
  static constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
  double t50 = NaN;            // s: input first at 50 % of its change
  double steady_state = NaN;   // response units: mean over the last steady_window seconds
  double response_time = NaN;  // s: from t50 to the first 90 % of steady_state
  double peak_value = NaN;     // response units, same sign as steady_state
  double peak_time = NaN;      // s, from t50
  double overshoot = NaN;      // (peak_value − steady_state)/steady_state, ≥ 0
  bool settled = false;        // the response varies by < settle_tolerance·|steady_state| in the window
  std::string note;            // why a value is NaN or settled is false; empty when all is well
};

// Fewer than 3 samples: every value NaN, the reason in `note` (a run shorter than two output
// intervals is a valid record, too short to measure). Throws std::invalid_argument for series of
// different sizes, t not strictly increasing, steady_window ≤ 0 or settle_tolerance < 0.
StepResponseMetrics step_response_metrics(const std::vector<double>& t, const std::vector<double>& input,
                                          const std::vector<double>& response, double steady_window = 1.0,
                                          double settle_tolerance = 0.02);

}  // namespace loopsim
