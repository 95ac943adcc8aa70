#include "model/joint_type.hpp"

#include <array>
#include <utility>

namespace loopsim {

namespace {
constexpr std::array<std::pair<std::string_view, JointType>, 12> kNames{{
    {"revolute", JointType::Revolute},   {"continuous", JointType::Continuous},
    {"prismatic", JointType::Prismatic}, {"fixed", JointType::Fixed},
    {"floating", JointType::Floating},   {"planar", JointType::Planar},
    {"spherical", JointType::Spherical}, {"universal", JointType::Universal},
    {"cylindrical", JointType::Cylindrical}, {"distance", JointType::Distance},
    {"revolute_spherical", JointType::RevoluteSpherical}, {"ball", JointType::Spherical},
}};
}  // namespace

std::string_view to_string(JointType t) {
  for (const auto& [name, type] : kNames)
    if (type == t) return name;
  return "unknown";
}

std::optional<JointType> joint_type_from_string(std::string_view s) {
  for (const auto& [name, type] : kNames)
    if (name == s) return type;
  return std::nullopt;
}

}  // namespace loopsim
