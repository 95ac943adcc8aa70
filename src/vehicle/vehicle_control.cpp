#include "vehicle/vehicle_control.hpp"

#include <algorithm>
#include <cmath>

#include "dynamics/body_points.hpp"
#include "dynamics/driver_profile.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/force_element.hpp"
#include "model/state.hpp"
#include "vehicle/tires.hpp"

namespace loopsim {

double tire_drive_force(const Effects& effects, int tire, const VecX& q, const VecX& v, const VecX& z) {
  if (!effects.tires || !effects.speed_control || effects.speed_control->driven_mask.empty()) return 0.0;
  const SpeedController& c = *effects.speed_control;
  return c.driven_mask[tire] ? drive_per_driven_tire(c, q, v, z) : 0.0;
}

double drive_per_driven_tire(const SpeedController& c, const VecX& q, const VecX& v, const VecX& z) {
  return c.driven.empty() ? 0.0 : c.force(q, v, z(0)) / static_cast<double>(c.driven.size());
}

double SpeedController::error(const VecX& q, const VecX& v) const { return speed - chassis_forward_speed(chassis, q, v); }

double SpeedController::force(const VecX& q, const VecX& v, double z) const {
  return total_mass * (kp * error(q, v) + ki * z);
}

namespace {
// `steering`: the handwheel profile written into the rack's driver profile (made by the drivers'
// motion, the table's row before this one). No force of its own; the driver does work.
class Steering final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model&) const override { return false; }
  void make(std::string_view, const Model& model, const Scene& scene, Effects& e) const override {
    if (!scene.steering) throw InputError(scene.effects_where, "effect 'steering' is named but the scene has no 'steering' block");
    const SteeringSettings& st = *scene.steering;
    const auto it = std::find_if(model.drivers.begin(), model.drivers.end(), [&](const Driver& d) { return d.name == st.driver; });
    if (it == model.drivers.end())
      throw InputError(st.where, "steering names unknown driver '" + st.driver + "' (the model's <driver> elements: " +
                                     driver_names(model) + ")");
    if (const auto d = scene.drivers.find(st.driver); d != scene.drivers.end())
      throw InputError(d->second.where, "driver '" + st.driver + "' is driven by the steering effect already; give it one motion");
    DriverProfile& p = e.drivers.at(static_cast<size_t>(it - model.drivers.begin()));
    // rack (m) = δ_H (°) / ratio / g (°/mm) / 1000
    const double scale = 1.0 / (st.ratio * st.linkage_gain_deg_per_mm * 1000.0);
    p = DriverProfile{};
    for (const auto& [t, deg] : st.handwheel_deg) p.table.emplace_back(t, deg * scale);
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
  // The integral starts where the controller balances the rolling resistance, so that a run at
  // constant speed starts without a controller transient.
  void start_aux(const Model& model, const Effects& e, const VecX& q, const VecX& v, VecX& z) const override {
    if (!(e.speed_control->ki > 0) || !e.tires) return;
    double resistance = 0.0;
    for (int k = 0; k < static_cast<int>(model.tires.size()); ++k) {
      const TireContact c = tire_contact(model, *e.tires, k, q, v, 0.0);
      resistance -= e.tires->units[k].spins() ? c.rolling_resistance : c.force.fx;
    }
    z(0) = resistance / (e.speed_control->total_mass * e.speed_control->ki);
  }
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
