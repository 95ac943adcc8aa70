#include "dynamics/driver_profile.hpp"

#include <algorithm>
#include <cmath>

namespace loopsim {

DriverMotion DriverProfile::at(double t, bool left_limit) const {
  DriverMotion m;
  constexpr double pi = 3.14159265358979323846;
  if (input) {
    m.value = input_value + input_rate * (t - input_t0);
    m.rate = input_rate;
    return m;
  }
  if (kind == DriverSettings::Kind::Ramp) {
    const DriverSettings& r = shape;
    // Right-continuous like the table's rate: at t0 the ramp's f̈, at t1 the held end's 0 (the step
    // loop lands on both; a step starting there integrates the motion that follows).
    if (left_limit ? t <= r.t0 : t < r.t0) m.value = r.from;
    else if (left_limit ? t > r.t1 : t >= r.t1) m.value = r.to;
    else {
      const double T = r.t1 - r.t0, s = (t - r.t0) / T, d = r.to - r.from;
      m.value = r.from + 0.5 * d * (1.0 - std::cos(pi * s));
      m.rate = 0.5 * d * pi / T * std::sin(pi * s);
      m.accel = 0.5 * d * pi * pi / (T * T) * std::cos(pi * s);
    }
    return m;
  }
  if (kind == DriverSettings::Kind::Sine) {
    const double w = 2.0 * pi * shape.frequency_hz, arg = w * t + shape.phase_deg * pi / 180.0;
    m.value = shape.offset + shape.amplitude * std::sin(arg);
    m.rate = shape.amplitude * w * std::cos(arg);
    m.accel = -shape.amplitude * w * w * std::sin(arg);
    return m;
  }
  if (table.empty()) return m;
  if (left_limit ? t <= table.front().first : t < table.front().first) {
    m.value = table.front().second;
    return m;
  }
  if (left_limit ? t > table.back().first : t >= table.back().first) {
    m.value = table.back().second;
    return m;
  }
  // The segment [lo, hi] holding t: at a row, the one after it (right) or before it (left).
  const auto hi = left_limit ? std::lower_bound(table.begin(), table.end(), t, [](const auto& row, double x) { return row.first < x; })
                             : std::upper_bound(table.begin(), table.end(), t, [](double x, const auto& row) { return x < row.first; });
  const auto lo = hi - 1;
  m.rate = (hi->second - lo->second) / (hi->first - lo->first);
  m.value = lo->second + (t - lo->first) * m.rate;
  return m;
}

std::vector<double> DriverProfile::corners() const {
  std::vector<double> t;
  if (kind == DriverSettings::Kind::Table)
    for (const auto& row : table) t.push_back(row.first);
  if (kind == DriverSettings::Kind::Ramp) t = {shape.t0, shape.t1};
  return t;
}

std::string driver_names(const Model& model) {
  std::string names;
  for (const Driver& d : model.drivers) names += (names.empty() ? "" : ", ") + d.name;
  return names.empty() ? std::string("none") : names;
}

std::vector<DriverProfile> make_driver_profiles(const Model& model, const Scene& scene) {
  std::vector<DriverProfile> out(model.drivers.size());
  for (const auto& entry : scene.drivers) {
    const std::string& name = entry.first;
    const DriverSettings& d = entry.second;
    const auto it = std::find_if(model.drivers.begin(), model.drivers.end(), [&](const Driver& x) { return x.name == name; });
    if (it == model.drivers.end())
      throw InputError(d.where, "drivers names unknown driver '" + name + "' (the model's <driver> elements: " + driver_names(model) + ")");
    DriverProfile& p = out[it - model.drivers.begin()];
    p.kind = d.kind;
    p.table = d.table;
    p.shape = d;
  }
  return out;
}

}  // namespace loopsim
