// The kinds of joint and loop closure loopsim knows, with the number of constraint rows each
// contributes (DESIGN.md §3) and the names used in files and reports.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace loopsim {

enum class JointType {
  Revolute, Continuous, Prismatic, Fixed, Floating, Planar,   // URDF
  Spherical, Universal, Cylindrical, Distance,                // loopsim extensions
  RevoluteSpherical  // a massless rod: revolute (axis) on the predecessor, spherical on the successor
};

// Rows of Φ a joint of this type contributes between two bodies.
constexpr int constraint_rows(JointType t) {
  switch (t) {
    case JointType::Revolute: case JointType::Continuous: case JointType::Prismatic: return 5;
    case JointType::Fixed: return 6;
    case JointType::Floating: return 0;
    case JointType::Planar: return 3;
    case JointType::Spherical: return 3;
    case JointType::Universal: return 4;
    case JointType::Cylindrical: return 4;
    case JointType::Distance: return 1;
    case JointType::RevoluteSpherical: return 2;  // |d| = L and axis·d = 0
  }
  return 0;
}

// Relative coordinates the joint allows (rotation angle for revolute, translation for prismatic).
constexpr bool has_scalar_coordinate(JointType t) {
  return t == JointType::Revolute || t == JointType::Continuous || t == JointType::Prismatic;
}

std::string_view to_string(JointType t);
// Parses a type name as written in files; "ball" is an alias of spherical. nullopt if unknown.
std::optional<JointType> joint_type_from_string(std::string_view s);

}  // namespace loopsim
