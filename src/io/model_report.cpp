#include "io/model_report.hpp"

#include <algorithm>

#include "dynamics/force_element.hpp"

#include <map>
#include <nlohmann/json.hpp>

namespace loopsim {

// Where each loop closure came from: the element (spelling) and its line.
std::string spelling_label(const Joint& j) {
  static const std::map<std::string, std::string> names{
      {"loop", "<loop>"},
      {"loop_joint", "<loop_joint> (legacy Drake / Isaac Sim / Dojo)"},
      {"constraint", "<constraint type=\"position\"> (URDF+)"},
      {"loop_constraint", "<loop_constraint> (URDF+ draft)"},
      {"drake:ball_constraint", "<drake:ball_constraint> (Drake)"},
      {"urdfdom constraint", "<constraint> with <parent>/<child> (urdfdom proposal)"},
      {"gazebo joint", "<gazebo><joint> (Gazebo/SDF)"},
      {"second parent joint", "<joint> giving its child a second parent"},
      {"Extended URDF sidecar", "closed_loop in the Extended URDF sidecar"}};
  const auto it = names.find(j.spelling);
  return it == names.end() ? j.spelling : it->second;
}

std::vector<std::pair<std::string, TypeCount>> constraints_by_type(const Model& m) {
  std::map<std::string, TypeCount> counts;
  std::vector<std::string> order;
  for (const Joint& j : m.joints) {
    std::string key(to_string(j.type));
    if (j.type == JointType::Continuous) key = "revolute";  // same rows; continuous only lacks limits
    if (!counts.count(key)) order.push_back(key);
    auto& c = counts[key];
    ++c.count;
    c.rows_each = j.rows;
    if (j.is_loop) ++c.loops;
  }
  for (const Coupling& c : m.couplings) {
    const std::string key = c.spelling == "mimic" ? "mimic" : "coupling";
    if (!counts.count(key)) order.push_back(key);
    ++counts[key].count;
    counts[key].rows_each = 1;
  }
  for (size_t d = 0; d < m.drivers.size(); ++d) {
    if (!counts.count("driver")) order.push_back("driver");
    ++counts["driver"].count;
    counts["driver"].rows_each = 1;
  }
  std::vector<std::pair<std::string, TypeCount>> out;
  for (const auto& k : order) out.emplace_back(k, counts[k]);
  return out;
}

std::vector<std::pair<std::string, std::string>> absolute_meshes(const Model& model) {
  std::vector<std::pair<std::string, std::string>> outside;
  for (const Link& l : model.links)
    for (const VisualSpec& v : l.visuals) {
      const std::string& uri = v.geometry.mesh_uri;
      if (v.geometry.kind == GeometrySpec::Kind::Mesh && (uri.rfind("file://", 0) == 0 || (!uri.empty() && uri[0] == '/')))
        outside.emplace_back(l.name, uri);
    }
  return outside;
}

BaseReport base_report(const Model& model) {
  BaseReport b;
  b.root_link = model.links[model.root_link].name;
  for (const JointSpec& t : model.tree_joints)
    if (t.spelling == "floating base") {
      b.floating = true;
      b.root_link = t.child;
    }
  return b;
}

std::vector<ElementCount> force_element_counts(const Model& model) {
  std::vector<ElementCount> out = {{"spring_dampers", "spring-dampers", model.spring_dampers.size()},
                                   {"bump_stops", "bump stops", model.bump_stops.size()},
                                   {"antiroll_bars", "anti-roll bars", model.antiroll_bars.size()},
                                   {"tires", "tyres", model.tires.size()}};
  for (const ModelElementKind* kind : model_element_kinds()) {
    std::string key(kind->label());
    std::replace(key.begin(), key.end(), ' ', '_');
    out.push_back({key, std::string(kind->label()), model.elements_of(*kind).size()});
  }
  return out;
}

std::string model_report_json(const Model& model, const MobilityReport& rep, const Diagnostics& diag) {
  const auto types = constraints_by_type(model);
  const auto outside = absolute_meshes(model);
  const BaseReport base = base_report(model);
  const bool floating = base.floating;
  const std::string& root_name = base.root_link;
  nlohmann::ordered_json j;
  j["model"] = model.name;
  j["file"] = model.file;
  j["bodies"] = model.nb();
  j["body_names"] = nlohmann::json::array();
  for (const auto& b : model.bodies) j["body_names"].push_back(b.name);
  j["ngc"] = rep.ngc;
  j["ncn"] = rep.ncn;
  j["dof_grubler"] = rep.dof_grubler;
  j["dof_rank"] = rep.dof_rank;
  j["rank"] = rep.rank;
  j["singular_at_zero"] = rep.singular_at_zero;
  j["rank_at_zero"] = rep.rank_at_zero;
  j["dof_at_zero"] = rep.dof_at_zero;
  j["closed_at_zero"] = rep.closed_at_zero;
  j["assembly"] = {{"iterations", rep.assembly.iterations},
                   {"restarts", rep.assembly.restarts},
                   {"residual", rep.assembly.residual},
                   {"zero_pose_residual", rep.zero_pose_residual}};
  auto& ct = j["constraints_by_type"] = nlohmann::ordered_json::object();
  for (const auto& [name, c] : types)
    ct[name] = {{"count", c.count}, {"loops", c.loops}, {"rows_each", c.rows_each}, {"rows", c.count * c.rows_each}};
  j["merged_fixed_joints"] = model.merged.size();
  j["base"] = floating ? "floating" : "fixed";
  j["root_link"] = root_name;
  auto& loops = j["loops"] = nlohmann::ordered_json::array();
  for (const Joint& l : model.joints)
    if (l.is_loop)
      loops.push_back({{"name", l.name}, {"type", std::string(to_string(l.type))}, {"spelling", l.spelling},
                       {"file", l.where.file}, {"line", l.where.line}});
  auto& couplings = j["couplings"] = nlohmann::ordered_json::array();
  for (const Coupling& c : model.couplings)
    couplings.push_back({{"name", c.name}, {"spelling", c.spelling}, {"line", c.where.line}});
  auto& elements = j["force_elements"] = nlohmann::ordered_json::object();
  for (const ElementCount& c : force_element_counts(model)) elements[c.key] = c.count;
  auto& red = j["redundant"] = nlohmann::ordered_json::array();
  for (int r : rep.redundant_rows) {
    const int owner = model.row_owner_joint[r];
    const std::string name = owner >= 0 ? model.joints[owner].name : model.couplings[-owner - 1].name;
    const std::string& label = model.row_labels[r];
    const auto q = label.rfind(" row '");
    red.push_back({{"row", r}, {"joint", name}, {"equation", label.substr(q + 6, label.size() - q - 7)}});
  }
  j["absolute_meshes"] = nlohmann::json::array();
  for (const auto& [link, uri] : outside) j["absolute_meshes"].push_back({{"link", link}, {"path", uri}});
  j["warnings"] = nlohmann::json::array();
  for (const auto& w : diag.warnings) j["warnings"].push_back(w.str());
  return j.dump(2);
}

}  // namespace loopsim
