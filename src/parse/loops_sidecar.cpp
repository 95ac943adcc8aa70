// The "Extended URDF" loop sidecar (Batto, De Matteis, Mansard 2025, arXiv 2504.04767; the files
// of Gepetto's example-parallel-robots): a YAML (or JSON) map beside robot.urdf,
//
//   closed_loop: [['closedloop1_A', 'closedloop1_B'], ...]   # pairs of frames (URDF links)
//   type: ['6d', ...]                                        # 6d: the frames coincide; 3d: their origins
//   name_mot: ['motor_hip1', ...]                            # actuated joints
//   joint_name: ['free_spherical_hip', ...]                  # joints whose type is replaced ...
//   joint_type: ['SPHERICAL', ...]                           # ... by this one
//
// read into the loop records of a RobotSpec; and the floating base, which also edits the spec.
#include <yaml-cpp/yaml.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "common/text.hpp"
#include "parse/yaml_document.hpp"
#include "parse/urdf.hpp"

namespace loopsim {

namespace {

namespace fs = std::filesystem;

int line_of(const YAML::Node& n) { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }

YAML::Node load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError({path, 0}, fs::exists(path) ? "cannot read the file" : "no such file");
  std::ostringstream text;
  text << in.rdbuf();
  YamlDocument doc = read_yaml_document(text.str());
  if (!doc.problem.empty()) throw InputError({path, doc.line}, doc.problem);
  return doc.root;
}

std::vector<std::pair<std::string, int>> strings(const YAML::Node& n, const std::string& path, const std::string& what) {
  if (!n.IsSequence()) throw InputError({path, line_of(n)}, what + " must be a list");
  std::vector<std::pair<std::string, int>> out;
  for (const auto& item : n) {
    if (!item.IsScalar()) throw InputError({path, line_of(item)}, what + " must be a list of names");
    out.emplace_back(item.as<std::string>(), line_of(item));
  }
  return out;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

void apply_loops_sidecar(const std::string& path, RobotSpec& spec, Diagnostics& diagnostics) {
  const YAML::Node root = load(path);
  if (!root.IsMap()) throw InputError({path, line_of(root)}, "a loop sidecar must be a map with 'closed_loop' and 'type'");
  static const std::set<std::string> known{"closed_loop", "type", "name_mot", "joint_name", "joint_type"};
  if (!root["closed_loop"] && !root["joint_name"])
    throw InputError({path, line_of(root)}, std::string("the loop sidecar has no 'closed_loop' (or 'joint_name') key") +
                                                (root["model"] ? ": it is a scene (give it to loopsim run, and the sidecar to --loops)" : ""));
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key))
      diagnostics.warn({path, line_of(kv.first)}, "unknown key '" + key + "' in the loop sidecar is ignored (known: closed_loop, type, name_mot, joint_name, joint_type)");
  }
  std::map<std::string, std::string> child_of_joint;
  std::map<std::string, JointSpec*> joint;
  for (auto& j : spec.joints) {
    child_of_joint[j.name] = j.child;
    joint[j.name] = &j;
  }
  std::set<std::string> links;
  for (const auto& l : spec.links) links.insert(l.name);
  auto frame_link = [&](const std::string& name, int line) {
    if (links.count(name)) return name;
    if (auto it = child_of_joint.find(name); it != child_of_joint.end()) return it->second;  // a joint frame is its child link's
    throw InputError({path, line}, "closed_loop names '" + name + "', which is no link or joint of " + spec.file);
  };

  if (const YAML::Node pairs = root["closed_loop"]) {
    if (!pairs.IsSequence()) throw InputError({path, line_of(pairs)}, "closed_loop must be a list of frame pairs");
    const YAML::Node types = root["type"];
    if (!types) throw InputError({path, line_of(pairs)}, "closed_loop needs a 'type' list (6d or 3d for each pair)");
    const auto type_names = strings(types, path, "type");
    if (type_names.size() != pairs.size())
      throw InputError({path, line_of(types)}, "type has " + std::to_string(type_names.size()) + " entries for " +
                                                   std::to_string(pairs.size()) + " closed_loop pairs");
    for (size_t k = 0; k < pairs.size(); ++k) {
      const auto names = strings(pairs[k], path, "each closed_loop entry");
      if (names.size() != 2) throw InputError({path, line_of(pairs[k])}, "each closed_loop entry must be a pair of frame names");
      JointSpec j;
      j.is_loop = true;
      j.spelling = "Extended URDF sidecar";
      j.where = {path, names[0].second};
      j.name = names[0].first + "_to_" + names[1].first;
      j.parent = frame_link(names[0].first, names[0].second);
      j.child = frame_link(names[1].first, names[1].second);
      const std::string t = lower(type_names[k].first);
      if (t == "6d") j.type = JointType::Fixed;
      else if (t == "3d") j.type = JointType::Spherical;
      else throw InputError({path, type_names[k].second}, "closed_loop type '" + type_names[k].first + "' is neither 6d (the frames coincide) nor 3d (their origins coincide)");
      spec.loops.push_back(std::move(j));
    }
  }
  if (const YAML::Node mot = root["name_mot"])
    for (const auto& [name, line] : strings(mot, path, "name_mot"))
      if (!joint.count(name))
        diagnostics.warn({path, line}, "name_mot names '" + name + "', which is no joint of " + spec.file + " (ignored)");
  const YAML::Node jn = root["joint_name"], jt = root["joint_type"];
  if (jn || jt) {
    if (!jn || !jt) throw InputError({path, line_of(jn ? jn : jt)}, "joint_name and joint_type go together (one type per joint)");
    const auto names = strings(jn, path, "joint_name"), types = strings(jt, path, "joint_type");
    if (names.size() != types.size())
      throw InputError({path, line_of(jt)}, "joint_type has " + std::to_string(types.size()) + " entries for " + std::to_string(names.size()) + " joint_name entries");
    for (size_t k = 0; k < names.size(); ++k) {
      auto it = joint.find(names[k].first);
      if (it == joint.end()) throw InputError({path, names[k].second}, "joint_name names '" + names[k].first + "', which is no joint of " + spec.file);
      const std::string t = lower(types[k].first);
      if (t != "spherical")
        throw InputError({path, types[k].second}, "joint_type '" + types[k].first + "' is not read (SPHERICAL is)");
      it->second->type = JointType::Spherical;  // the joint's frame stays; it turns freely about its origin
      it->second->spelling = "joint (spherical by the sidecar)";
    }
  }
}

void warn_unread_sidecars(const std::string& urdf_path, const std::string& given, Diagnostics& diagnostics) {
  const fs::path urdf(urdf_path);
  const fs::path dir = urdf.parent_path().empty() ? fs::path(".") : urdf.parent_path();
  std::error_code ec;
  const fs::path given_abs = given.empty() ? fs::path() : fs::weakly_canonical(given, ec);
  int seen = 0;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end && seen < 2000; it.increment(ec), ++seen) {
    const fs::path p = it->path();
    const std::string ext = lower(p.extension().string());
    if (ext != ".yaml" && ext != ".yml" && ext != ".json") continue;
    std::error_code e2;
    if (!it->is_regular_file(e2) || it->file_size(e2) > (1u << 20)) continue;
    if (!given.empty() && fs::weakly_canonical(p, e2) == given_abs) continue;
    const bool same_stem = p.stem() == urdf.stem();
    // A folder of results beside the model is not parsed: only files with the stem, or whose
    // first 64 kB mention closed_loop.
    std::ifstream in(p, std::ios::binary);
    std::string head(64 * 1024, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<size_t>(in.gcount()));
    if (!same_stem && head.find("closed_loop") == std::string::npos) continue;
    YAML::Node root;
    try {
      std::ifstream whole(p, std::ios::binary);
      const std::string text((std::istreambuf_iterator<char>(whole)), std::istreambuf_iterator<char>());
      YamlDocument doc = read_yaml_document(text);
      if (!doc.problem.empty()) throw std::runtime_error(doc.problem);
      root = doc.root;
    } catch (...) {
      if (same_stem)
        diagnostics.warn({p.string(), 0}, "'" + p.filename().string() + "' beside " + urdf.filename().string() +
                                              " has its stem but is not valid YAML/JSON; if it describes loops, they are not read");
      continue;
    }
    if (!root.IsMap()) continue;
    if (const YAML::Node cl = root["closed_loop"]) {
      diagnostics.warn({p.string(), line_of(cl)}, "'" + p.filename().string() + "' beside " + urdf.filename().string() +
                                                     " has closed_loop keys (an Extended URDF loop sidecar) and was not given: its loops are not read; "
                                                     "pass it with --loops " + p.string() + " (check) or the scene key 'loops'");
    } else if (same_stem && !root["model"]) {  // a scene names its model; anything else with the stem may be loops
      diagnostics.warn({p.string(), 0}, "'" + p.filename().string() + "' beside " + urdf.filename().string() +
                                            " has the URDF's stem and was not read; if it describes loops, pass it with --loops");
    }
  }
}

void make_base_floating(RobotSpec& spec, Diagnostics& diagnostics) {
  std::set<std::string> children;
  for (const auto& j : spec.joints) children.insert(j.child);
  const LinkSpec* root = nullptr;
  for (const auto& l : spec.links)
    if (!children.count(l.name)) {
      root = &l;
      break;
    }
  if (!root) return;  // the builder says what is wrong with the tree
  if (root->name == "world") {
    diagnostics.warn(root->where, "the root link is called 'world', the world itself: the base stays fixed");
    return;
  }
  std::string world = "world";
  for (const auto& l : spec.links)
    if (l.name == world) world = "loopsim_world";
  JointSpec j;
  j.name = "floating_base";
  for (const auto& other : spec.joints)
    if (other.name == j.name) j.name = "loopsim_floating_base";
  j.where = root->where;
  j.type = JointType::Floating;
  j.spelling = "floating base";
  j.parent = world;
  j.child = root->name;
  LinkSpec w;
  w.name = world;
  w.where = root->where;
  spec.links.insert(spec.links.begin(), w);
  spec.joints.insert(spec.joints.begin(), j);
}

}  // namespace loopsim
