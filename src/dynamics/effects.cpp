#include "dynamics/effects.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "dynamics/body_points.hpp"
#include "dynamics/constraints.hpp"
#include "dynamics/driver_profile.hpp"
#include "dynamics/force_element.hpp"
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

namespace {

// Gravity: m g on every body (world), potential −Σ m g·r (zero at the world origin).
class Gravity final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model&) const override { return true; }
  void make(std::string_view, const Model&, const Scene&, Effects& e) const override { e.gravity = true; }
  bool active(const Effects& e) const override { return e.gravity; }
  void add_forces(const Model& model, const Effects& e, double, const VecX&, const VecX&, const VecX&, VecX& Q) const override {
    for (int b = 0; b < model.nb(); ++b) Q.segment<3>(6 * b) += model.bodies[b].mass * e.g;
  }
  bool conservative(const Effects&) const override { return true; }
  double potential(const Model& model, const Effects& e, const VecX& q) const override {
    double V = 0.0;
    for (int b = 0; b < model.nb(); ++b) V -= model.bodies[b].mass * e.g.dot(body_position(q, b));
    return V;
  }
};

// F along joint j's coordinate (virtual work through its gradient on both bodies).
void add_joint_force(const Model& model, int j, const VecX& q, double F, VecX& Q) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Row6 gp, gs;
  joint_coordinate(model, j, q, nan, &gp, &gs);
  add_body(Q, model.joints[j].body_p, gp, F);
  add_body(Q, model.joints[j].body_s, gs, F);
}

// The scene's `loads` (and those Simulation::set_joint_effort appends): an effort along a joint
// coordinate, constant or a table in t. Not an effect name: they act whenever the scene has them.
class SceneLoads final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model&) const override { return true; }
  void make(std::string_view, const Model& model, const Scene& scene, Effects& e) const override {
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
  }
  bool active(const Effects& e) const override { return !e.loads.empty(); }
  void add_forces(const Model& model, const Effects& e, double t, const VecX& q, const VecX&, const VecX&, VecX& Q) const override {
    for (const JointLoad& l : e.loads) add_joint_force(model, l.joint, q, l.at(t), Q);
  }
  bool conservative(const Effects&) const override { return false; }
  void add_time_breakpoints(const Effects& e, std::vector<double>& t) const override {
    for (const JointLoad& l : e.loads)
      for (const auto& row : l.table) t.push_back(row.first);
  }
  void make_static(Effects& e) const override { e.loads.clear(); }
};

// <dynamics damping> of the joints with a coordinate: −c q̇_j along it.
class JointDamping final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model& model) const override {
    return std::any_of(model.joints.begin(), model.joints.end(), [](const Joint& j) { return j.damping > 0.0; });
  }
  void make(std::string_view, const Model& model, const Scene&, Effects& e) const override {
    e.joint_damping = true;
    for (size_t j = 0; j < model.joints.size(); ++j)
      if (model.joints[j].damping > 0.0 && has_scalar_coordinate(model.joints[j].type)) e.damped_joints.push_back(static_cast<int>(j));
  }
  bool active(const Effects& e) const override { return e.joint_damping || !e.damped_joints.empty(); }
  void add_forces(const Model& model, const Effects& e, double, const VecX& q, const VecX& v, const VecX&, VecX& Q) const override {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int j : e.damped_joints) add_joint_force(model, j, q, -model.joints[j].damping * joint_coordinate_rates(model, j, q, v, nan).rate, Q);
  }
  bool conservative(const Effects& e) const override { return !e.joint_damping; }
  void make_static(Effects& e) const override {
    e.joint_damping = false;
    e.damped_joints.clear();
  }
};

// The drivers' prescribed motion (the scene's `drivers`, zero for the others; steering, the next
// row, writes the rack's): no force, but the corners of its tables are time breakpoints. Made always.
class DriverMotions final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model&) const override { return true; }
  void make(std::string_view, const Model& model, const Scene& scene, Effects& e) const override {
    e.drivers = make_driver_profiles(model, scene);
  }
  bool active(const Effects& e) const override { return !e.drivers.empty(); }
  void add_forces(const Model&, const Effects&, double, const VecX&, const VecX&, const VecX&, VecX&) const override {}
  bool conservative(const Effects&) const override { return true; }  // as before the table: a driver's work is not checked
  void add_time_breakpoints(const Effects& e, std::vector<double>& t) const override {
    for (const DriverProfile& d : e.drivers)
      for (double c : d.corners()) t.push_back(c);
  }
};

}  // namespace

const ForceElement& gravity_element() {
  static const Gravity element;
  return element;
}
const ForceElement& scene_loads_element() {
  static const SceneLoads element;
  return element;
}
const ForceElement& joint_damping_element() {
  static const JointDamping element;
  return element;
}
const ForceElement& driver_motions_element() {
  static const DriverMotions element;
  return element;
}

Effects make_effects(const Model& model, const Scene& scene) {
  Effects e;
  e.g = scene.gravity;
  for (const ForceElementEntry& row : force_element_table()) {
    const bool listed = row.name.empty() || (scene.effects ? std::find(scene.effects->begin(), scene.effects->end(), row.name) != scene.effects->end()
                                                             : row.element->listed_by_default(row.name, model));
    if (listed) row.element->make(row.name, model, scene, e);
  }
  return e;
}

const std::any* Effects::part(const ForceElement* element) const {
  for (const auto& [el, data] : parts)
    if (el == element) return &data;
  return nullptr;
}

int Effects::aux_size() const {
  int n = 0;
  for (const ForceElement* el : force_elements_in_order())
    if (el->active(*this)) n += el->aux_size(*this);
  return n;
}

bool Effects::conservative() const {
  for (const ForceElement* el : force_elements_in_order())
    if (el->active(*this) && !el->conservative(*this)) return false;
  return true;
}

void set_driver_motion(const Effects& effects, double t, ConstraintWorkspace& ws, bool left_limit) {
  for (size_t d = 0; d < effects.drivers.size(); ++d) ws.drivers[d] = effects.drivers[d].at(t, left_limit);
}

std::vector<double> time_breakpoints(const Effects& effects) {
  std::vector<double> t;
  for (const ForceElement* el : force_elements_in_order())
    if (el->active(effects)) el->add_time_breakpoints(effects, t);
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end()), t.end());
  return t;
}

void aux_derivative(const Effects& effects, const VecX& q, const VecX& v, const VecX& z, VecX& zdot) {
  zdot.resize(effects.aux_size());
  for (const ForceElement* el : force_elements_in_order())
    if (el->active(effects)) el->aux_derivative(effects, q, v, z, zdot);
}

void generalized_forces(const Model& model, const Effects& effects, double t, const VecX& q, const VecX& v, const VecX& z,
                        VecX& Q) {
  Q.setZero(model.ngc());
  for (int b = 0; b < model.nb(); ++b) {
    const Vec3 w = v.segment<3>(6 * b + 3);
    Q.segment<3>(6 * b + 3) = -w.cross(model.bodies[b].inertia * w);
  }
  for (const ForceElement* el : force_elements_in_order())
    if (el->active(effects)) el->add_forces(model, effects, t, q, v, z, Q);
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
  for (const ForceElement* el : force_elements_in_order())
    if (el->active(effects)) V += el->potential(model, effects, q);
  return V;
}

}  // namespace loopsim
