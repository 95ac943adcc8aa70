#include "vehicle/tires.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "dynamics/body_points.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/force_element.hpp"
#include "dynamics/kinematics.hpp"
#include "vehicle/vehicle_control.hpp"

namespace loopsim {

namespace {

constexpr double kMinSpeed = 0.1;  // m/s: the slip angle's denominator near rest, and the rolling-resistance sign blend
constexpr double kBrakeBlend = 0.5;  // rad/s: the brake torque's sign blend about zero relative spin

// The spin joint of a spinning wheel: a revolute joint of the tyre's body to another body whose
// axis is the tyre's spin axis (to 1e-6 in the direction cosine); −1 for a welded wheel.
int spin_joint(const Model& model, const Tire& tire) {
  for (size_t i = 0; i < model.joints.size(); ++i) {
    const Joint& j = model.joints[i];
    if (j.type != JointType::Revolute && j.type != JointType::Continuous) continue;
    const bool succ = j.body_s == tire.body, pred = j.body_p == tire.body;
    if (succ == pred) continue;  // not this body's joint (or one from the body to itself)
    const Vec3 axis = (succ ? j.X_SJ.R : j.X_PJ.R) * j.axis;
    if (std::abs(axis.dot(tire.axis)) < 1.0 - 1e-6) continue;
    if ((succ ? j.body_p : j.body_s) != kGround) return static_cast<int>(i);
  }
  return -1;
}

double group_value(const Tire& tire, const std::string& group, const std::string& key, bool required, double fallback,
                   const std::string& why) {
  const auto g = tire.groups.find(group);
  if (g != tire.groups.end()) {
    const auto v = g->second.find(key);
    if (v != g->second.end()) return v->second;
  }
  if (required)
    throw InputError(tire.where, "tire '" + tire.name + "' needs <" + group + " " + key + "=\"...\"/>" + why);
  return fallback;
}

}  // namespace

double TireSet::brake_at(double t) const {
  if (brake_torque.empty()) return 0.0;
  if (t <= brake_torque.front().first) return brake_torque.front().second;
  if (t >= brake_torque.back().first) return brake_torque.back().second;
  const auto hi = std::upper_bound(brake_torque.begin(), brake_torque.end(), t,
                                   [](double x, const auto& row) { return x < row.first; });
  const auto lo = hi - 1;
  return lo->second + (t - lo->first) / (hi->first - lo->first) * (hi->second - lo->second);
}

TireSet make_tire_set(const Model& model, const TireSettings& settings) {
  TireSet set;
  set.geometry = model.tires;
  set.brake_torque = settings.brake_torque;
  const auto law = tire_model_from_string(settings.model);
  if (!law) throw InputError(settings.where, "unknown tyre model '" + settings.model + "'");
  set.law = *law;
  set.road_height = settings.road_height;
  const std::string for_law = " for the " + settings.model + " tyre model";
  for (const Tire& t : model.tires) {
    TireUnit u;
    u.vertical_stiffness = group_value(t, "vertical", "stiffness", true, 0, "");
    u.vertical_damping = group_value(t, "vertical", "damping", false, 0, "");
    u.rolling_resistance = group_value(t, "rolling_resistance", "coefficient", false, 0, "");
    if (!(u.vertical_stiffness > 0) || !(u.vertical_damping >= 0) || !(u.rolling_resistance >= 0))
      throw InputError(t.where, "tire '" + t.name + "' needs vertical stiffness > 0, damping >= 0 and rolling_resistance >= 0");
    TireParams& p = u.params;
    p.width = t.width;
    u.spin_joint = spin_joint(model, t);
    if (u.spin_joint >= 0) {
      const Joint& j = model.joints[u.spin_joint];
      u.carrier = j.body_s == t.body ? j.body_p : j.body_s;
    }
    const bool needs_cornering = set.law != TireModel::Pacejka && set.law != TireModel::UA;
    p.nominal_load = group_value(t, "cornering", "nominal_load", needs_cornering, 0, for_law);
    p.c1 = group_value(t, "cornering", "c1", needs_cornering, 0, for_law);
    p.c2 = group_value(t, "cornering", "c2", needs_cornering, 0, for_law);
    if (needs_cornering && (!(p.nominal_load > 0) || !(p.c1 > 0) || !(p.c2 > 0)))
      throw InputError(t.group_where.count("cornering") ? t.group_where.at("cornering") : t.where,
                       "tire '" + t.name + "' needs <cornering> nominal_load, c1 and c2 > 0");
    if (set.law == TireModel::Bilinear) {
      p.mu = group_value(t, "bilinear", "mu", true, 0, for_law);
      p.alpha1 = group_value(t, "bilinear", "alpha1", false, 0, "");
      p.slope2 = group_value(t, "bilinear", "slope2", false, 0, "");
      if (!(p.mu > 0) || !(p.alpha1 >= 0))
        throw InputError(t.where, "tire '" + t.name + "' needs <bilinear> mu > 0 and alpha1 >= 0");
    }
    if (set.law == TireModel::Fiala) {
      p.umax = group_value(t, "fiala", "umax", true, 0, for_law);
      p.umin = group_value(t, "fiala", "umin", true, 0, for_law);
      p.cslip = group_value(t, "fiala", "cslip", false, 0, "");
      if (!(p.umax > 0) || !(p.umin > 0) || p.umin > p.umax)
        throw InputError(t.where, "tire '" + t.name + "' needs <fiala> 0 < umin <= umax");
    }
    if (set.law == TireModel::Pacejka) {
      p.has_pacejka = true;
      const char* keys[] = {"fz0", "pcy1", "pdy1", "pdy2", "pey1", "pey2", "pky1", "pky2"};
      double* slots[] = {&p.fz0, &p.pcy1, &p.pdy1, &p.pdy2, &p.pey1, &p.pey2, &p.pky1, &p.pky2};
      for (int k = 0; k < 8; ++k) *slots[k] = group_value(t, "pacejka", keys[k], true, 0, for_law);
      if (!(p.fz0 > 0) || !(p.pcy1 > 0) || p.pky2 == 0)
        throw InputError(t.where, "tire '" + t.name + "' needs <pacejka> fz0 > 0, pcy1 > 0 and pky2 != 0");
    }
    if (set.law == TireModel::UA) {
      p.ua_calpha = group_value(t, "ua", "calpha", true, 0, for_law);
      p.ua_cslip = group_value(t, "ua", "cslip", true, 0, for_law);
      p.ua_umax = group_value(t, "ua", "umax", true, 0, for_law);
      p.ua_umin = group_value(t, "ua", "umin", true, 0, for_law);
      p.ua_relaxation = group_value(t, "ua", "relaxation_length", false, 0, "");
      if (!(p.ua_calpha > 0) || !(p.ua_cslip > 0) || !(p.ua_umin > 0) || !(p.ua_umin <= p.ua_umax) ||
          !(p.ua_relaxation >= 0))
        throw InputError(t.group_where.count("ua") ? t.group_where.at("ua") : t.where,
                         "tire '" + t.name + "' needs <ua> calpha > 0, cslip > 0, 0 < umin <= umax and relaxation_length >= 0");
      if (p.ua_relaxation > 0 && settings.relaxation) u.relaxation_state = set.relaxation_states++;
    }
    // The pure-lateral laws need a longitudinal stiffness once the wheel spins (κ ≠ 0).
    if (u.spins() && (set.law == TireModel::Linear || set.law == TireModel::Bilinear || set.law == TireModel::Pacejka)) {
      p.long_stiffness = group_value(t, "longitudinal", "stiffness", true, 0,
                                     " for the " + settings.model + " tyre model on a spinning wheel");
      p.long_mu = group_value(t, "longitudinal", "mu", true, 0, "");
      if (!(p.long_stiffness > 0) || !(p.long_mu > 0))
        throw InputError(t.group_where.count("longitudinal") ? t.group_where.at("longitudinal") : t.where,
                         "tire '" + t.name + "' needs <longitudinal> stiffness > 0 and mu > 0");
    }
    set.units.push_back(u);
  }
  if (!set.brake_torque.empty()) {
    // Front and rear axle by the wheel centre's x in the model's zero pose: the brake shares.
    std::vector<int> spinning;
    for (size_t k = 0; k < set.units.size(); ++k)
      if (set.units[k].spins()) spinning.push_back(static_cast<int>(k));
    if (spinning.empty())
      throw InputError(settings.where, "tires.brake_torque_n_m needs spinning wheels (a tyre on a revolute spin joint); " +
                                           model.file + " has none");
    const VecX q0 = forward_kinematics(model, {});
    std::vector<double> x(set.units.size());
    double lo = 1e300, hi = -1e300;
    for (int k : spinning) {
      x[k] = (body_pose(q0, model.tires[k].body) * model.tires[k].center).x();
      lo = std::min(lo, x[k]);
      hi = std::max(hi, x[k]);
    }
    const double split = 0.5 * (lo + hi);
    int nf = 0, nr = 0;
    for (int k : spinning) (x[k] > split || hi - lo < 1e-9 ? nf : nr) += 1;
    for (int k : spinning) {
      const bool front = x[k] > split || hi - lo < 1e-9;
      set.units[k].brake_share = front ? (nr ? settings.brake_front_share : 1.0) / nf : (1.0 - settings.brake_front_share) / nr;
    }
  }
  return set;
}

namespace {

TireContact contact(const TireSet& set, int k, const VecX& q, const VecX& v, double drive, const VecX* z) {
  const Tire& tire = set.geometry[k];
  const TireUnit& unit = set.units[k];
  TireContact c;
  const Transform X = body_pose(q, tire.body);
  const Vec3 C = X * tire.center;
  const Vec3 a = X.R * tire.axis;
  const Vec3 n = Vec3::UnitZ();
  Vec3 down = -(n - n.dot(a) * a);
  const double dn = down.norm();
  if (dn < 1e-9) return c;  // wheel lying flat: no rolling contact
  down /= dn;
  const double h = C.z() - set.road_height;
  const double dz = -down.z();  // |d_z| > 0
  c.deflection = tire.radius * dz - h;
  if (c.deflection <= 0.0 || h <= 0.0) return c;
  c.point = C + down * (h / dz);
  c.n = n;
  c.e_x = a.cross(n).normalized();
  c.e_y = n.cross(c.e_x);
  Vec3 w = X.R * v.segment<3>(6 * tire.body + 3);
  const Vec3 rdot = v.segment<3>(6 * tire.body);
  const Vec3 Vc = rdot + w.cross(C - X.p);
  double vsx = 0.0;
  if (unit.spins()) {
    // The wheel's material point at P slips at V_sx; without its spin relative to the carrier (the
    // joint's rate about a; the carrier's own rotation, e.g. the chassis's pitch, stays) it moves at V_x.
    vsx = (rdot + w.cross(c.point - X.p)).dot(c.e_x);
    const Vec3 wc = body_pose(q, unit.carrier).R * v.segment<3>(6 * unit.carrier + 3);
    w -= (w - wc).dot(a) * a;
  }
  const Vec3 Vp = rdot + w.cross(c.point - X.p);
  c.vx = Vp.dot(c.e_x);
  const double vy = Vp.dot(c.e_y);
  c.alpha = std::atan(vy / std::max(std::abs(c.vx), kMinSpeed));
  if (unit.spins()) c.kappa = -vsx / std::max(std::abs(c.vx), kMinSpeed);
  c.alpha_law = (z && unit.relaxation_state >= 0 && z->size() >= set.relaxation_states)
                    ? (*z)(z->size() - set.relaxation_states + unit.relaxation_state)
                    : c.alpha;
  c.fz = std::max(0.0, unit.vertical_stiffness * c.deflection - unit.vertical_damping * Vc.dot(n));
  c.in_contact = true;
  c.force = tire_force(set.law, unit.params, c.fz, c.alpha_law, c.kappa);
  c.rolling_resistance = -unit.rolling_resistance * c.fz * std::tanh(c.vx / kMinSpeed);
  if (unit.spins())
    c.rolling_moment = c.rolling_resistance * (c.point - C).norm();  // about a, on the wheel: F_x stays the law's
  else
    c.force.fx += c.rolling_resistance + drive;
  return c;
}

}  // namespace

TireContact tire_contact(const Model&, const TireSet& set, int k, const VecX& q, const VecX& v, double drive, const VecX* z) {
  return contact(set, k, q, v, drive, z);
}

double relative_spin_rate(const TireSet& set, int k, const VecX& q, const VecX& v) {
  const Tire& tire = set.geometry[k];
  const TireUnit& unit = set.units[k];
  if (!unit.spins()) return 0.0;
  const Transform X = body_pose(q, tire.body);
  const Vec3 a = X.R * tire.axis;
  const Vec3 w = X.R * v.segment<3>(6 * tire.body + 3);
  const Vec3 wc = body_pose(q, unit.carrier).R * v.segment<3>(6 * unit.carrier + 3);
  return (w - wc).dot(a);
}

void add_tire_forces(const Model& model, const TireSet& set, double t, const VecX& q, const VecX& v, const VecX& z,
                     double drive, const std::vector<char>& driven, VecX& Q) {
  const double brake = set.brake_at(t);
  for (int k = 0; k < static_cast<int>(set.geometry.size()); ++k) {
    const Tire& tire = set.geometry[k];
    const TireUnit& unit = set.units[k];
    const double dk = !driven.empty() && driven[k] ? drive : 0.0;
    if (unit.spins()) {
      // Drive and brake torques about the spin axis, on the wheel and back on its carrier.
      double T = dk * tire.radius;
      if (brake > 0.0 && unit.brake_share > 0.0)
        T -= brake * unit.brake_share * std::tanh(relative_spin_rate(set, k, q, v) / kBrakeBlend);
      if (T != 0.0) {
        const Transform X = body_pose(q, tire.body);
        const Vec3 M = T * (X.R * tire.axis), C = X * tire.center;
        add_world_force(q, Q, tire.body, C, Vec3::Zero(), M);
        add_world_force(q, Q, unit.carrier, C, Vec3::Zero(), -M);
      }
    }
    const TireContact c = tire_contact(model, set, k, q, v, dk, &z);
    if (!c.in_contact) continue;
    const Vec3 F = c.force.fx * c.e_x + c.force.fy * c.e_y + c.fz * c.n;
    Vec3 M = c.force.mz * c.n;
    if (unit.spins()) M += c.rolling_moment * (body_pose(q, tire.body).R * tire.axis);
    add_world_force(q, Q, tire.body, c.point, F, M);
  }
}

void tire_relaxation_derivative(const TireSet& set, const VecX& q, const VecX& v, const VecX& z, VecX& zdot) {
  if (z.size() < set.relaxation_states || zdot.size() != z.size())
    throw std::logic_error("tire_relaxation_derivative: z and zdot must hold the relaxation states");
  for (int k = 0; k < static_cast<int>(set.units.size()); ++k) {
    const TireUnit& unit = set.units[k];
    if (unit.relaxation_state < 0) continue;
    const TireContact c = contact(set, k, q, v, 0.0, nullptr);
    const int i = static_cast<int>(z.size()) - set.relaxation_states + unit.relaxation_state;
    zdot(i) = c.in_contact ? std::abs(c.vx) / unit.params.ua_relaxation * (c.alpha - z(i)) : 0.0;
  }
}

double tire_potential(const Model& model, const TireSet& set, const VecX& q) {
  double V = 0.0;
  const VecX v0 = VecX::Zero(model.ngc());
  for (int k = 0; k < static_cast<int>(set.geometry.size()); ++k) {
    const TireContact c = tire_contact(model, set, k, q, v0, 0.0);
    if (c.in_contact) V += 0.5 * set.units[k].vertical_stiffness * c.deflection * c.deflection;
  }
  return V;
}

namespace {
// Every <tire> of the model (`tires`) with the scene's law; the speed controller's drive on the
// driven ones. Auxiliary states: the relaxed slip angles, the last entries of z.
class Tires final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model& model) const override { return !model.tires.empty(); }
  void make(std::string_view, const Model& model, const Scene& scene, Effects& e) const override {
    if (model.tires.empty()) throw InputError(scene.effects_where, "effect 'tires' is named but " + model.file + " has no <tire>");
    e.tires = make_tire_set(model, scene.tires);
  }
  bool active(const Effects& e) const override { return e.tires.has_value(); }
  void add_forces(const Model& model, const Effects& e, double t, const VecX& q, const VecX& v, const VecX& z, VecX& Q) const override {
    static const std::vector<char> none;
    const SpeedController* c = e.speed_control ? &*e.speed_control : nullptr;
    add_tire_forces(model, *e.tires, t, q, v, z, c ? drive_per_driven_tire(*c, q, v, z) : 0.0, c ? c->driven_mask : none, Q);
  }
  bool conservative(const Effects&) const override { return false; }
  double potential(const Model& model, const Effects& e, const VecX& q) const override { return tire_potential(model, *e.tires, q); }
  int aux_size(const Effects& e) const override { return e.tires->relaxation_states; }
  void aux_derivative(const Effects& e, const VecX& q, const VecX& v, const VecX& z, VecX& zdot) const override {
    if (e.tires->relaxation_states > 0) tire_relaxation_derivative(*e.tires, q, v, z, zdot);
  }
  // A spinning wheel's spin: no force at rest depends on its angle.
  void add_neutral_joints(const Model&, const Effects& e, std::vector<int>& joints) const override {
    for (const TireUnit& u : e.tires->units)
      if (u.spin_joint >= 0) joints.push_back(u.spin_joint);
  }
  // Spinning wheels start rolling (κ = 0): Ω = V·e_x / r about the spin axis through the wheel
  // centre C (r = |P − C|, the loaded radius tire_contact takes as the rolling radius); a rotation
  // about the spin axis changes only the spin joint's rate.
  void start_velocities(const Model& model, const Effects& e, const Scene& scene, const VecX& q, VecX& v) const override {
    if (!scene.initial_velocity) return;
    for (int k = 0; k < static_cast<int>(model.tires.size()); ++k) {
      if (!e.tires->units[k].spins()) continue;
      const TireContact c = tire_contact(model, *e.tires, k, q, v, 0.0);
      if (!c.in_contact) continue;
      const Tire& tire = model.tires[k];
      const Transform X = body_pose(q, tire.body);
      const Vec3 C = X * tire.center, a = X.R * tire.axis;
      const double spin = scene.initial_velocity->dot(c.e_x) / (c.point - C).norm();
      v.segment<3>(6 * tire.body + 3) += X.R.transpose() * (spin * a);
      v.segment<3>(6 * tire.body) += (spin * a).cross(X.p - C);
    }
  }
};
}  // namespace

const ForceElement& tire_element() {
  static const Tires element;
  return element;
}

}  // namespace loopsim
