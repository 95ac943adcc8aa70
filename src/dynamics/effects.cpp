#include "dynamics/effects.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "dynamics/body_points.hpp"
#include "dynamics/constraints.hpp"
#include "dynamics/force_elements.hpp"
#include "dynamics/kinematics.hpp"
#include "model/state.hpp"

namespace loopsim {

double JointLoad::at(double t) const {
  if (table.empty()) return effort;
  if (t <= table.front().first) return table.front().second;
  if (t >= table.back().first) return table.back().second;
  const auto hi = std::upper_bound(table.begin(), table.end(), t, [](double x, const auto& row) { return x < row.first; });
  const auto lo = hi - 1;
  const double s = (t - lo->first) / (hi->first - lo->first);
  return lo->second + s * (hi->second - lo->second);
}

Effects make_effects(const Model& model, const Scene& scene) {
  Effects e;
  auto listed = [&](const std::string& name) {
    if (!scene.effects) {  // key omitted: every effect the model defines, plus gravity
      if (name == "gravity") return true;
      if (name == "springs" || name == "dampers") return !model.spring_dampers.empty();
      if (name == "joint_damping")
        return std::any_of(model.joints.begin(), model.joints.end(), [](const Joint& j) { return j.damping > 0.0; });
      if (name == "bumpstops") return !model.bump_stops.empty();
      if (name == "antiroll") return !model.antiroll_bars.empty();
      if (name == "tires") return !model.tires.empty();
      return false;  // scene-side effects need their settings: named explicitly
    }
    return std::find(scene.effects->begin(), scene.effects->end(), name) != scene.effects->end();
  };
  e.gravity = listed("gravity");
  e.g = scene.gravity;
  e.springs = listed("springs");
  e.dampers = listed("dampers");
  e.joint_damping = listed("joint_damping");
  e.bumpstops = listed("bumpstops");
  e.antiroll = listed("antiroll");
  if (e.antiroll) {
    const VecX q0 = forward_kinematics(model, {});
    for (const AntiRollBar& bar : model.antiroll_bars) e.antiroll_offsets.push_back(antiroll_height_difference(bar, q0));
  }
  if (e.joint_damping)
    for (size_t j = 0; j < model.joints.size(); ++j)
      if (model.joints[j].damping > 0.0 && has_scalar_coordinate(model.joints[j].type)) e.damped_joints.push_back(static_cast<int>(j));
  for (const auto& l : scene.loads) {
    const int j = model.find_joint(l.joint);
    if (j < 0) throw InputError(l.where, "load on unknown joint '" + l.joint + "' (not a moving joint or loop of " + model.file + ")");
    if (!has_scalar_coordinate(model.joints[j].type))
      throw InputError(l.where, "load on joint '" + l.joint + "', which has no single coordinate to act along");
    JointLoad load;
    load.joint = j;
    load.effort = l.effort.value_or(0.0);
    load.table = l.table;
    e.loads.push_back(std::move(load));
  }
  if (listed("tires")) {
    if (model.tires.empty()) throw InputError(scene.effects_where, "effect 'tires' is named but " + model.file + " has no <tire>");
    e.tires = make_tire_set(model, scene.tires);
  }
  e.steering = listed("steering");
  if (e.steering && !scene.steering)
    throw InputError(scene.effects_where, "effect 'steering' is named but the scene has no 'steering' block");
  e.drivers = make_driver_profiles(model, scene, e.steering);
  if (listed("speed_control")) {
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
  if (listed("aero")) {
    if (!scene.aero) throw InputError(scene.effects_where, "effect 'aero' is named but the scene has no 'aero' block");
    e.aero = AeroDrag{make_chassis_ref(model, scene, scene.aero->where, "aero"), 0.5 * scene.aero->density * scene.aero->cd_area};
  }
  return e;
}

void set_driver_motion(const Effects& effects, double t, ConstraintWorkspace& ws, bool left_limit) {
  for (size_t d = 0; d < effects.drivers.size(); ++d) ws.drivers[d] = effects.drivers[d].at(t, left_limit);
}

double tire_drive_force(const Effects& effects, int tire, const VecX& q, const VecX& v, const VecX& z) {
  if (!effects.tires || !effects.speed_control || effects.speed_control->driven_mask.empty()) return 0.0;
  const SpeedController& c = *effects.speed_control;
  return c.driven_mask[tire] ? drive_per_driven_tire(c, q, v, z) : 0.0;
}

double drive_per_driven_tire(const SpeedController& c, const VecX& q, const VecX& v, const VecX& z) {
  return c.driven.empty() ? 0.0 : c.force(q, v, z(0)) / static_cast<double>(c.driven.size());
}

std::vector<double> time_breakpoints(const Effects& effects) {
  std::vector<double> t;
  for (const DriverProfile& d : effects.drivers)
    for (double c : d.corners()) t.push_back(c);
  for (const JointLoad& l : effects.loads)
    for (const auto& row : l.table) t.push_back(row.first);
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end()), t.end());
  return t;
}

void aux_derivative(const Effects& effects, const VecX& q, const VecX& v, const VecX& z, VecX& zdot) {
  zdot.resize(effects.aux_size());
  if (effects.speed_control) zdot(0) = effects.speed_control->error(q, v);
  if (effects.tires && effects.tires->relaxation_states > 0) tire_relaxation_derivative(*effects.tires, q, v, z, zdot);
}

void generalized_forces(const Model& model, const Effects& effects, double t, const VecX& q, const VecX& v, const VecX& z,
                        VecX& Q) {
  Q.setZero(model.ngc());
  for (int b = 0; b < model.nb(); ++b) {
    const Body& body = model.bodies[b];
    const Vec3 w = v.segment<3>(6 * b + 3);
    Q.segment<3>(6 * b + 3) = -w.cross(body.inertia * w);
    if (effects.gravity) Q.segment<3>(6 * b) = body.mass * effects.g;
  }
  if (effects.springs || effects.dampers) add_spring_damper_forces(model, effects.springs, effects.dampers, q, v, Q);
  if (effects.bumpstops) add_bump_stop_forces(model, q, Q);
  if (effects.antiroll) add_antiroll_forces(model, effects.antiroll_offsets, q, Q);
  if (effects.tires) {
    static const std::vector<char> none;
    const SpeedController* c = effects.speed_control ? &*effects.speed_control : nullptr;
    add_tire_forces(model, *effects.tires, t, q, v, z, c ? drive_per_driven_tire(*c, q, v, z) : 0.0, c ? c->driven_mask : none, Q);
  }
  if (effects.speed_control && effects.speed_control->driven.empty()) {
    const SpeedController& c = *effects.speed_control;
    const Vec3 F = c.force(q, v, z(0)) * chassis_heading(c.chassis, q);
    add_world_force(q, Q, c.chassis.body, body_position(q, c.chassis.body), F);
  }
  if (effects.aero) {
    const Vec3 V = v.segment<3>(6 * effects.aero->chassis.body);
    const int b = effects.aero->chassis.body;
    add_world_force(q, Q, b, body_position(q, b), -effects.aero->coefficient * V.norm() * V);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto joint_force = [&](int j, double F) {
    Row6 gp, gs;
    joint_coordinate(model, j, q, nan, &gp, &gs);
    add_body(Q, model.joints[j].body_p, gp, F);
    add_body(Q, model.joints[j].body_s, gs, F);
  };
  for (const JointLoad& l : effects.loads) joint_force(l.joint, l.at(t));
  for (int j : effects.damped_joints)
    joint_force(j, -model.joints[j].damping * joint_coordinate_rates(model, j, q, v, nan).rate);
}

double kinetic_energy(const Model& model, const VecX& v) {
  double T = 0.0;
  for (int b = 0; b < model.nb(); ++b) {
    const Vec3 rd = v.segment<3>(6 * b), w = v.segment<3>(6 * b + 3);
    T += 0.5 * (model.bodies[b].mass * rd.squaredNorm() + w.dot(model.bodies[b].inertia * w));
  }
  return T;
}

double potential_energy(const Model& model, const Effects& effects, const VecX& q) {
  double V = 0.0;
  if (effects.gravity)
    for (int b = 0; b < model.nb(); ++b) V -= model.bodies[b].mass * effects.g.dot(body_position(q, b));
  if (effects.springs) V += spring_potential(model, q);
  if (effects.bumpstops) V += bump_stop_potential(model, q);
  if (effects.antiroll) V += antiroll_potential(model, effects.antiroll_offsets, q);
  if (effects.tires) V += tire_potential(model, *effects.tires, q);
  return V;
}

}  // namespace loopsim
