#include "model/model.hpp"

namespace loopsim {

int term_rows(PrimitiveKind kind) { return kind == PrimitiveKind::Point ? 3 : 1; }

namespace {

template <class T>
int find(const std::unordered_map<std::string, int>& index, const std::vector<T>& items, const std::string& n) {
  if (!index.empty() || items.empty()) {
    const auto it = index.find(n);
    return it == index.end() ? -1 : it->second;
  }
  for (size_t i = 0; i < items.size(); ++i)
    if (items[i].name == n) return static_cast<int>(i);
  return -1;
}

template <class T>
void index(std::unordered_map<std::string, int>& out, const std::vector<T>& items) {
  out.clear();
  out.reserve(items.size());
  for (size_t i = 0; i < items.size(); ++i) out.emplace(items[i].name, static_cast<int>(i));  // first wins
}

}  // namespace

int Model::find_link(const std::string& n) const { return find(link_index_, links, n); }
int Model::find_joint(const std::string& n) const { return find(joint_index_, joints, n); }
int Model::find_tree_joint(const std::string& n) const { return find(tree_joint_index_, tree_joints, n); }
int Model::find_body(const std::string& n) const { return find(body_index_, bodies, n); }

std::vector<const ModelElement*> Model::elements_of(const ModelElementKind& kind) const {
  std::vector<const ModelElement*> out;
  for (const ModelElement& e : elements)
    if (e.kind == &kind) out.push_back(&e);
  return out;
}

void Model::index_names() {
  index(link_index_, links);
  index(joint_index_, joints);
  index(tree_joint_index_, tree_joints);
  index(body_index_, bodies);
}

}  // namespace loopsim
