#include "model/model.hpp"

namespace loopsim {

int term_rows(PrimitiveKind kind) { return kind == PrimitiveKind::Point ? 3 : 1; }

int Model::find_link(const std::string& n) const {
  for (size_t i = 0; i < links.size(); ++i)
    if (links[i].name == n) return static_cast<int>(i);
  return -1;
}

int Model::find_joint(const std::string& n) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == n) return static_cast<int>(i);
  return -1;
}

int Model::find_tree_joint(const std::string& n) const {
  for (size_t i = 0; i < tree_joints.size(); ++i)
    if (tree_joints[i].name == n) return static_cast<int>(i);
  return -1;
}

int Model::find_body(const std::string& n) const {
  for (size_t i = 0; i < bodies.size(); ++i)
    if (bodies[i].name == n) return static_cast<int>(i);
  return -1;
}

}  // namespace loopsim
