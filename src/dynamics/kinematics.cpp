#include "dynamics/kinematics.hpp"

#include <stdexcept>

namespace loopsim {

Transform joint_motion(JointType type, const Vec3& axis, double value) {
  switch (type) {
    case JointType::Revolute:
    case JointType::Continuous:
      return {Eigen::AngleAxisd(value, axis.normalized()).toRotationMatrix(), Vec3::Zero()};
    case JointType::Prismatic:
      return {Mat3::Identity(), value * axis.normalized()};
    default:
      return {};
  }
}

VecX forward_kinematics(const Model& model, const std::map<std::string, double>& joint_values) {
  for (const auto& [name, value] : joint_values)
    if (model.find_tree_joint(name) < 0) throw std::invalid_argument("unknown tree joint '" + name + "'");
  std::vector<Transform> X_WL(model.links.size());
  X_WL[model.root_link] = Transform::identity();
  for (int k : model.tree_order) {
    const JointSpec& j = model.tree_joints[k];
    const int p = model.find_link(j.parent), c = model.find_link(j.child);
    const auto it = joint_values.find(j.name);
    const double value = it == joint_values.end() ? 0.0 : it->second;
    X_WL[c] = X_WL[p] * j.X_PJ * joint_motion(j.type, j.axis, value);
  }
  VecX q(model.nq());
  for (int b = 0; b < model.nb(); ++b) {
    const int top = model.find_link(model.bodies[b].name);
    set_body_pose(q, b, X_WL[top] * model.links[top].X_BL.inverse());
  }
  return q;
}

std::vector<Transform> link_poses(const Model& model, const VecX& q) {
  std::vector<Transform> out(model.links.size());
  for (size_t l = 0; l < model.links.size(); ++l) {
    const Link& link = model.links[l];
    out[l] = link.body == kGround ? link.X_BL : body_pose(q, link.body) * link.X_BL;
  }
  return out;
}

}  // namespace loopsim
