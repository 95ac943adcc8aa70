#include "dynamics/effects.hpp"

#include <algorithm>
#include <limits>

#include "dynamics/constraints.hpp"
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
      return false;
    }
    return std::find(scene.effects->begin(), scene.effects->end(), name) != scene.effects->end();
  };
  e.gravity = listed("gravity");
  e.g = scene.gravity;
  e.springs = listed("springs");
  e.dampers = listed("dampers");
  e.joint_damping = listed("joint_damping");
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
  return e;
}

namespace {

using Row6 = Eigen::Matrix<double, 1, 6>;

void add_body(VecX& Q, int b, const Row6& g, double F) {
  if (b != kGround) Q.segment<6>(6 * b) += F * g.transpose();
}

// World point r + A s of body b, its velocity, and the Jacobian blocks w.r.t. (δr, δθ).
struct PointState {
  Vec3 p = Vec3::Zero(), v = Vec3::Zero();
  Eigen::Matrix<double, 3, 6> J = Eigen::Matrix<double, 3, 6>::Zero();
};

PointState point_state(const VecX& q, const VecX& v, int b, const Vec3& s) {
  PointState out;
  if (b == kGround) {
    out.p = s;
    return out;
  }
  const Transform X = body_pose(q, b);
  out.p = X * s;
  out.J.leftCols<3>().setIdentity();
  out.J.rightCols<3>() = -X.R * skew(s);
  out.v = out.J * v.segment<6>(6 * b);
  return out;
}

}  // namespace

void generalized_forces(const Model& model, const Effects& effects, double t, const VecX& q, const VecX& v, VecX& Q) {
  Q.setZero(model.ngc());
  for (int b = 0; b < model.nb(); ++b) {
    const Body& body = model.bodies[b];
    const Vec3 w = v.segment<3>(6 * b + 3);
    Q.segment<3>(6 * b + 3) = -w.cross(body.inertia * w);
    if (effects.gravity) Q.segment<3>(6 * b) = body.mass * effects.g;
  }
  if (effects.springs || effects.dampers) {
    for (const SpringDamper& sd : model.spring_dampers) {
      const PointState a = point_state(q, v, sd.body_i, sd.s_i), c = point_state(q, v, sd.body_j, sd.s_j);
      const Vec3 d = c.p - a.p;
      const double len = d.norm();
      if (len < 1e-12) continue;  // coincident points: the direction is undefined, so is the force
      const Vec3 u = d / len;
      double tension = 0.0;
      if (effects.springs) tension += sd.stiffness * (len - sd.free_length);
      if (effects.dampers) tension += sd.damping * u.dot(c.v - a.v);
      // ℓ = |d|, ∂ℓ/∂x = uᵀ (J_c − J_a): a tension pulls the points together (force −tension along ℓ).
      add_body(Q, sd.body_i, -u.transpose() * a.J, -tension);
      add_body(Q, sd.body_j, u.transpose() * c.J, -tension);
    }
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
  if (effects.springs) {
    const VecX v0 = VecX::Zero(model.ngc());
    for (const SpringDamper& sd : model.spring_dampers) {
      const double len = (point_state(q, v0, sd.body_j, sd.s_j).p - point_state(q, v0, sd.body_i, sd.s_i).p).norm();
      V += 0.5 * sd.stiffness * (len - sd.free_length) * (len - sd.free_length);
    }
  }
  return V;
}

}  // namespace loopsim
