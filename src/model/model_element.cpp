#include "model/model_element.hpp"

#include "model/model.hpp"

namespace loopsim {

int resolve_link(const Model& model, const std::string& name, const SourceLocation& where, const std::string& what) {
  const int l = model.find_link(name);
  if (l < 0) throw InputError(where, what + " names unknown link '" + name + "'");
  return l;
}

int resolve_coordinate_joint(const Model& model, const std::string& name, const SourceLocation& where, const std::string& what) {
  const int j = model.find_joint(name);
  if (j < 0) {
    const bool fixed = model.find_tree_joint(name) >= 0;
    throw InputError(where, what + (fixed ? " names joint '" + name + "', which is fixed (welded: it has no coordinate)"
                                          : " names unknown joint '" + name + "'"));
  }
  if (!has_scalar_coordinate(model.joints[j].type))
    throw InputError(where, what + " names joint '" + name + "', which has no single coordinate (it is " +
                                std::string(to_string(model.joints[j].type)) + ")");
  return j;
}

}  // namespace loopsim
