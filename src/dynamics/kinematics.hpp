// Forward kinematics: body poses from joint values along the URDF tree (loops left open), and
// link poses from body coordinates.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "model/model.hpp"
#include "model/state.hpp"

namespace loopsim {

// The motion a tree joint of this type adds at joint value `value` (rad or m), in the joint frame.
Transform joint_motion(JointType type, const Vec3& axis, double value);

// q (7·nb) with every tree joint at the given value (others at zero: the URDF zero pose).
// Unknown joint names throw std::invalid_argument.
VecX forward_kinematics(const Model& model, const std::map<std::string, double>& joint_values = {});

// X_WL of every link (Model::links order) at q.
std::vector<Transform> link_poses(const Model& model, const VecX& q);

}  // namespace loopsim
