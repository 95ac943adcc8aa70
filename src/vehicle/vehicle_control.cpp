#include "vehicle/vehicle_control.hpp"

#include <algorithm>
#include <cmath>

#include "dynamics/body_points.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/force_element.hpp"
#include "model/state.hpp"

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

namespace {
std::string driver_names(const Model& model) {
  std::string names;
  for (const Driver& d : model.drivers) names += (names.empty() ? "" : ", ") + d.name;
  return names.empty() ? std::string("none") : names;
}

void apply_scene_drivers(const Model& model, const Scene& scene, const std::string& steered, std::vector<DriverProfile>& out) {
  for (const auto& entry : scene.drivers) {
    const std::string& name = entry.first;
    const DriverSettings& d = entry.second;
    const auto it = std::find_if(model.drivers.begin(), model.drivers.end(), [&](const Driver& x) { return x.name == name; });
    if (it == model.drivers.end())
      throw InputError(d.where, "drivers names unknown driver '" + name + "' (the model's <driver> elements: " + driver_names(model) + ")");
    if (name == steered)
      throw InputError(d.where, "driver '" + name + "' is driven by the steering effect already; give it one motion");
    DriverProfile& p = out[it - model.drivers.begin()];
    p.kind = d.kind;
    p.table = d.table;
    p.shape = d;
  }
}
}  // namespace

std::vector<DriverProfile> make_driver_profiles(const Model& model, const Scene& scene, bool steering) {
  std::vector<DriverProfile> out(model.drivers.size());
  if (!steering) {
    apply_scene_drivers(model, scene, "", out);
    return out;
  }
  const SteeringSettings& st = *scene.steering;
  const auto it = std::find_if(model.drivers.begin(), model.drivers.end(), [&](const Driver& d) { return d.name == st.driver; });
  if (it == model.drivers.end())
  {
    std::string names;
    for (const Driver& d : model.drivers) names += (names.empty() ? "" : ", ") + d.name;
    throw InputError(st.where, "steering names unknown driver '" + st.driver + "' (the model's <driver> elements: " +
                                   (names.empty() ? std::string("none") : names) + ")");
  }
  DriverProfile& p = out[it - model.drivers.begin()];
  // rack (m) = δ_H (°) / ratio / g (°/mm) / 1000
  const double scale = 1.0 / (st.ratio * st.linkage_gain_deg_per_mm * 1000.0);
  for (const auto& [t, deg] : st.handwheel_deg) p.table.emplace_back(t, deg * scale);
  apply_scene_drivers(model, scene, st.driver, out);
  return out;
}

ChassisRef make_chassis_ref(const Model& model, const Scene& scene, const SourceLocation& needed_by, const std::string& what) {
  if (scene.vehicle.chassis.empty())
    throw InputError(needed_by, what + " needs 'vehicle: {chassis: LINK}' in the scene (the link of the vehicle frame)");
  const int l = model.find_link(scene.vehicle.chassis);
  if (l < 0) throw InputError(scene.vehicle.where, "vehicle.chassis names unknown link '" + scene.vehicle.chassis + "'");
  if (model.links[l].body == kGround)
    throw InputError(scene.vehicle.where, "vehicle.chassis '" + scene.vehicle.chassis + "' is welded to the ground");
  return {model.links[l].body, model.links[l].X_BL};
}

Vec3 chassis_heading(const ChassisRef& c, const VecX& q) {
  const Vec3 x = body_pose(q, c.body).R * c.X_BC.R.col(0);
  const Vec3 h(x.x(), x.y(), 0.0);
  return h.norm() > 1e-12 ? Vec3(h / h.norm()) : Vec3::UnitX();
}

double chassis_forward_speed(const ChassisRef& c, const VecX& q, const VecX& v) {
  return chassis_heading(c, q).dot(v.segment<3>(6 * c.body));
}

double SpeedController::error(const VecX& q, const VecX& v) const { return speed - chassis_forward_speed(chassis, q, v); }

double SpeedController::force(const VecX& q, const VecX& v, double z) const {
  return total_mass * (kp * error(q, v) + ki * z);
}

namespace {
// `steering`: the handwheel profile on the rack's driver (DriverProfile, made with the drivers'
// motion after the table's named rows). No force of its own; the driver does work.
class Steering final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model&) const override { return false; }
  void make(std::string_view, const Model&, const Scene& scene, Effects& e) const override {
    if (!scene.steering) throw InputError(scene.effects_where, "effect 'steering' is named but the scene has no 'steering' block");
    e.steering = true;
  }
  bool active(const Effects& e) const override { return e.steering; }
  void add_forces(const Model&, const Effects&, double, const VecX&, const VecX&, const VecX&, VecX&) const override {}
  bool conservative(const Effects&) const override { return false; }
};

// `speed_control`: the forward-speed PI controller, at the driven tyres (the tyre element applies
// it there) or at the chassis COM. Auxiliary state: its integral, z(0).
class SpeedControl final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model&) const override { return false; }
  void make(std::string_view, const Model& model, const Scene& scene, Effects& e) const override {
    if (!scene.speed_control)
      throw InputError(scene.effects_where, "effect 'speed_control' is named but the scene has no 'speed_control' block");
    const SpeedControlSettings& sc = *scene.speed_control;
    SpeedController c;
    c.chassis = make_chassis_ref(model, scene, sc.where, "speed_control");
    c.speed = sc.speed;
    c.kp = sc.kp;
    c.ki = sc.ki;
    for (const Body& b : model.bodies) c.total_mass += b.mass;
    for (const auto& name : sc.driven) {
      const auto it = std::find_if(model.tires.begin(), model.tires.end(), [&](const Tire& t) { return t.name == name; });
      if (it == model.tires.end()) throw InputError(sc.where, "speed_control.driven names unknown tire '" + name + "'");
      if (!e.tires) throw InputError(sc.where, "speed_control.driven needs the 'tires' effect");
      c.driven.push_back(static_cast<int>(it - model.tires.begin()));
    }
    if (!c.driven.empty()) {
      c.driven_mask.assign(model.tires.size(), 0);
      for (int k : c.driven) c.driven_mask[k] = 1;
    }
    e.speed_control = c;
  }
  bool active(const Effects& e) const override { return e.speed_control.has_value(); }
  void add_forces(const Model&, const Effects& e, double, const VecX& q, const VecX& v, const VecX& z, VecX& Q) const override {
    const SpeedController& c = *e.speed_control;
    if (!c.driven.empty()) return;  // on the driven tyres (Tires::add_forces)
    const Vec3 F = c.force(q, v, z(0)) * chassis_heading(c.chassis, q);
    add_world_force(q, Q, c.chassis.body, body_position(q, c.chassis.body), F);
  }
  bool conservative(const Effects&) const override { return false; }
  int aux_size(const Effects&) const override { return 1; }
  void aux_derivative(const Effects& e, const VecX& q, const VecX& v, const VecX&, VecX& zdot) const override {
    zdot(0) = e.speed_control->error(q, v);
  }
  void make_static(Effects& e) const override { e.speed_control.reset(); }
};

// `aero`: drag −½ ρ c_dA |V| V at the chassis COM.
class Aero final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model&) const override { return false; }
  void make(std::string_view, const Model& model, const Scene& scene, Effects& e) const override {
    if (!scene.aero) throw InputError(scene.effects_where, "effect 'aero' is named but the scene has no 'aero' block");
    e.aero = AeroDrag{make_chassis_ref(model, scene, scene.aero->where, "aero"), 0.5 * scene.aero->density * scene.aero->cd_area};
  }
  bool active(const Effects& e) const override { return e.aero.has_value(); }
  void add_forces(const Model&, const Effects& e, double, const VecX& q, const VecX& v, const VecX&, VecX& Q) const override {
    const Vec3 V = v.segment<3>(6 * e.aero->chassis.body);
    const int b = e.aero->chassis.body;
    add_world_force(q, Q, b, body_position(q, b), -e.aero->coefficient * V.norm() * V);
  }
  bool conservative(const Effects&) const override { return false; }
  void make_static(Effects& e) const override { e.aero.reset(); }
};
}  // namespace

const ForceElement& steering_element() {
  static const Steering element;
  return element;
}
const ForceElement& speed_control_element() {
  static const SpeedControl element;
  return element;
}
const ForceElement& aero_element() {
  static const Aero element;
  return element;
}

}  // namespace loopsim
