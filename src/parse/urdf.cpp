// The one translation unit that includes urdfdom and tinyxml2 (DESIGN.md §7.5).
#include "parse/urdf.hpp"

#include "common/text.hpp"
#include "io/files.hpp"

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <tuple>

#include "model/model_builder.hpp"
#include "parse/resource_path.hpp"

namespace loopsim {

namespace {

using tinyxml2::XMLElement;

// ---------------------------------------------------------------------------------------------
// Schema of the elements loopsim reads: allowed attributes and children. Lookup by
// "parent>tag" first (names that mean different things in different places), then by "tag".
struct ElementSchema {
  std::set<std::string> attributes;
  std::set<std::string> children;
  bool opaque = false;  // foreign subtree (gazebo, transmission): not checked
};

const std::map<std::string, ElementSchema>& schema() {
  static const std::map<std::string, ElementSchema> s = {
      {"robot", {{"name", "version"},
                 {"link", "joint", "material", "loop", "loop_joint", "constraint", "loop_constraint",
                  "drake:ball_constraint", "coupling", "spring_damper", "bump_stop", "antiroll_bar", "tire", "driver",
                  "transmission", "gazebo"}}},
      {"link", {{"name", "type"}, {"inertial", "visual", "collision"}}},
      {"inertial", {{}, {"origin", "mass", "inertia"}}},
      {"origin", {{"xyz", "rpy"}, {}}},
      {"mass", {{"value"}, {}}},
      {"inertia", {{"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}, {}}},
      {"visual", {{"name"}, {"origin", "geometry", "material"}}},
      {"collision", {{"name"}, {"origin", "geometry"}}},
      {"geometry", {{}, {"box", "cylinder", "sphere", "mesh"}}},
      {"box", {{"size"}, {}}},
      {"cylinder", {{"radius", "length"}, {}}},
      {"sphere", {{"radius"}, {}}},
      {"mesh", {{"filename", "scale"}, {}}},
      {"material", {{"name"}, {"color", "texture"}}},
      {"color", {{"rgba"}, {}}},
      {"texture", {{"filename"}, {}}},
      {"joint", {{"name", "type", "independent"},
                 {"parent", "child", "origin", "axis", "limit", "dynamics", "mimic", "calibration", "safety_controller"}}},
      {"joint>parent", {{"link"}, {}}},
      {"joint>child", {{"link"}, {}}},
      {"axis", {{"xyz"}, {}}},
      {"axis2", {{"xyz"}, {}}},
      {"limit", {{"lower", "upper", "effort", "velocity"}, {}}},
      {"dynamics", {{"damping", "friction"}, {}}},
      {"mimic", {{"joint", "multiplier", "offset"}, {}}},
      {"calibration", {{"rising", "falling", "reference_position"}, {}}},
      {"safety_controller", {{"soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"}, {}}},
      {"loop", {{"name", "type", "independent"}, {"predecessor", "successor", "axis", "axis2", "length", "limit", "dynamics"}}},
      {"predecessor", {{"link"}, {"origin"}}},
      {"successor", {{"link"}, {"origin"}}},
      {"length", {{"value"}, {}}},
      {"loop_joint", {{"name", "type"}, {"link1", "link2", "axis", "axis2", "length", "limit", "dynamics", "origin"}}},
      {"link1", {{"link", "xyz", "rpy"}, {"origin"}}},
      {"link2", {{"link", "xyz", "rpy"}, {"origin"}}},
      {"constraint", {{"name", "type"}, {"predecessor", "successor"}}},
      {"loop_constraint", {{"name", "type"}, {"parent", "child", "parent_origin", "child_origin", "axis", "axis2", "length"}}},
      {"loop_constraint>parent", {{"link", "xyz", "rpy"}, {"origin"}}},
      {"loop_constraint>child", {{"link", "xyz", "rpy"}, {"origin"}}},
      {"parent_origin", {{"xyz", "rpy"}, {}}},
      {"child_origin", {{"xyz", "rpy"}, {}}},
      {"drake:ball_constraint", {{"name"}, {"drake:ball_constraint_body_A", "drake:ball_constraint_body_B",
                                            "drake:ball_constraint_p_AP", "drake:ball_constraint_p_BQ"}}},
      {"drake:ball_constraint_body_A", {{"name"}, {}}},
      {"drake:ball_constraint_body_B", {{"name"}, {}}},
      {"drake:ball_constraint_p_AP", {{"value"}, {}}},
      {"drake:ball_constraint_p_BQ", {{"value"}, {}}},
      {"coupling", {{"name"}, {"predecessor", "successor", "ratio", "offset"}}},
      {"coupling>predecessor", {{"link"}, {}}},
      {"coupling>successor", {{"link"}, {}}},
      {"ratio", {{"value"}, {}}},
      {"spring_damper", {{"name", "stiffness", "damping", "damping_degressivity", "free_length"}, {"predecessor", "successor"}}},
      {"bump_stop", {{"name", "stiffness", "min_length", "max_length"}, {"predecessor", "successor"}}},
      {"antiroll_bar", {{"name", "stiffness"}, {"frame", "left", "right"}}},
      {"antiroll_bar>frame", {{"link"}, {}}},
      {"antiroll_bar>left", {{"link"}, {"origin"}}},
      {"antiroll_bar>right", {{"link"}, {"origin"}}},
      {"tire", {{"name", "link", "radius", "width"}, {"origin", "axis", "vertical", "rolling_resistance", "cornering", "bilinear", "fiala", "pacejka"}}},
      {"vertical", {{"stiffness", "damping"}, {}}},
      {"rolling_resistance", {{"coefficient"}, {}}},
      {"cornering", {{"nominal_load", "c1", "c2"}, {}}},
      {"bilinear", {{"mu", "alpha1", "slope2"}, {}}},
      {"fiala", {{"umax", "umin", "cslip"}, {}}},
      {"pacejka", {{"fz0", "pcy1", "pdy1", "pdy2", "pey1", "pey2", "pky1", "pky2"}, {}}},
      {"driver", {{"name", "joint"}, {}}},
      {"offset", {{"value"}, {}}},
      {"transmission", {{}, {}, true}},
      {"gazebo", {{}, {}, true}},
  };
  return s;
}

// How many numbers an attribute holds (0: not numeric).
size_t numeric_arity(const std::string& tag, const std::string& attr) {
  static const std::set<std::string> triples{"xyz", "rpy", "size", "scale"};
  static const std::set<std::string> scalars{"ixx", "ixy", "ixz", "iyy", "iyz", "izz", "radius", "length", "lower", "upper",
                                             "effort", "velocity", "damping", "friction", "multiplier", "offset", "stiffness", "free_length",
                                             "rising", "falling", "reference_position", "soft_lower_limit",
                                             "soft_upper_limit", "k_position", "k_velocity"};
  if (triples.count(attr)) return 3;
  if (attr == "rgba") return 4;
  if (attr == "value") return tag.rfind("drake:ball_constraint_p_", 0) == 0 ? 3 : 1;
  if (scalars.count(attr)) return tag == "mesh" ? 0 : 1;
  return 0;
}

const ElementSchema* find_schema(const std::string& parent, const std::string& tag) {
  const auto& s = schema();
  auto it = s.find(parent + ">" + tag);
  if (it != s.end()) return &it->second;
  it = s.find(tag);
  return it == s.end() ? nullptr : &it->second;
}

class Reader {
 public:
  Reader(std::string file, std::string base_dir, const UrdfOptions& options, Diagnostics& diagnostics)
      : file_(std::move(file)), base_dir_(std::move(base_dir)), options_(options), diag_(diagnostics) {}

  RobotSpec read(const std::string& xml) {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
      std::string detail = doc.ErrorStr() ? doc.ErrorStr() : "";
      // tinyxml2 prefixes "Error=... ErrorID=... Line number=N:"; keep what follows.
      const auto colon = detail.find(": ");
      detail = colon == std::string::npos ? std::string() : detail.substr(colon + 2);
      throw InputError(at(doc.ErrorLineNum()), std::string("malformed XML (") + doc.ErrorName() + ")" +
                                                   (detail.empty() ? "" : ": " + detail));
    }
    const XMLElement* robot = doc.RootElement();
    if (!robot || std::string(robot->Name()) != "robot")
      throw InputError(at(robot ? robot->GetLineNum() : 1), "the document's root element must be <robot>");
    robot_line_ = robot->GetLineNum();
    check_schema(robot, "");
    flush_schema_warnings();

    RobotSpec spec;
    spec.file = file_;
    spec.name = attr_or(robot, "name", "");
    if (spec.name.empty()) throw InputError(at(robot), "<robot> needs a name attribute");

    index(robot);
    precheck();
    read_standard(xml, spec);
    read_extensions(robot, spec);
    return spec;
  }

 private:
  std::string file_, base_dir_;
  const UrdfOptions& options_;
  Diagnostics& diag_;
  int robot_line_ = 1;

  struct Unknown {
    int first_line;
    int count;
    std::string what;
  };
  std::map<std::string, Unknown> unknown_;  // reported once each

  struct LinkXml {
    const XMLElement* element = nullptr;
    const XMLElement* inertial = nullptr;
    const XMLElement* inertia = nullptr;
    std::vector<int> visual_mesh_lines, collision_mesh_lines;
  };
  std::map<std::string, LinkXml> links_;
  std::vector<std::string> link_order_;
  std::vector<const XMLElement*> joints_;
  std::map<std::string, const XMLElement*> joint_by_name_;

  SourceLocation at(int line) const { return {file_, line}; }
  SourceLocation at(const XMLElement* e) const { return {file_, e ? e->GetLineNum() : robot_line_}; }

  // ----- schema --------------------------------------------------------------------------------
  void note_unknown(const std::string& key, int line, std::string what) {
    auto [it, fresh] = unknown_.try_emplace(key, Unknown{line, 0, std::move(what)});
    ++it->second.count;
  }

  void check_schema(const XMLElement* e, const std::string& parent) {
    const std::string tag = e->Name();
    const ElementSchema* s = find_schema(parent, tag);
    if (!s) {
      note_unknown(parent + ">" + tag, e->GetLineNum(), "unknown element <" + tag + "> in <" + parent + "> is ignored");
      return;
    }
    if (s->opaque) return;
    for (const auto* a = e->FirstAttribute(); a; a = a->Next()) {
      const std::string name = a->Name();
      if (name.rfind("xmlns", 0) == 0 || name.find(':') != std::string::npos) continue;  // namespaces
      if (!s->attributes.count(name))
        note_unknown(tag + "@" + name, e->GetLineNum(), "unknown attribute '" + name + "' on <" + tag + "> is ignored");
      // Every number is checked here, with its line, before urdfdom (which has no lines, and
      // would let "nan" through) reads it.
      if (const size_t n = numeric_arity(tag, name)) numbers(e, name.c_str(), a->Value(), n);
      // Names become CSV columns and appear in messages; paths are opened.
      static const std::set<std::string> names{"name", "link", "joint", "filename"};
      if (names.count(name)) {
        const std::string problem = text_problem(a->Value());
        if (!problem.empty())
          throw InputError(at(e), "<" + tag + "> attribute '" + name + "' " + problem + "; names and paths must be UTF-8 text without control characters");
      }
    }
    for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      if (!s->children.count(c->Name())) {
        note_unknown(tag + ">" + c->Name(), c->GetLineNum(),
                     std::string("unknown element <") + c->Name() + "> in <" + tag + "> is ignored");
        continue;
      }
      check_schema(c, tag);
    }
  }

  void flush_schema_warnings() {
    std::vector<std::pair<int, std::string>> sorted;
    for (const auto& [key, u] : unknown_)
      sorted.emplace_back(u.first_line, u.what + (u.count > 1 ? " (" + std::to_string(u.count) + " times)" : ""));
    std::sort(sorted.begin(), sorted.end());
    for (auto& [line, what] : sorted) diag_.warn(at(line), what);
  }

  // ----- values --------------------------------------------------------------------------------
  static std::string attr_or(const XMLElement* e, const char* name, const std::string& fallback) {
    const char* v = e ? e->Attribute(name) : nullptr;
    return v ? std::string(v) : fallback;
  }

  std::vector<double> numbers(const XMLElement* e, const char* name, const std::string& text, size_t n) const {
    std::istringstream s(text);
    std::vector<double> out;
    std::string token;
    while (s >> token) {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0' || !std::isfinite(v))
        throw InputError(at(e), "attribute '" + std::string(name) + "' of <" + e->Name() + "> must be " +
                                    std::to_string(n) + " finite number" + (n > 1 ? "s" : "") + ", not '" + text + "'");
      out.push_back(v);
    }
    if (out.size() != n)
      throw InputError(at(e), "attribute '" + std::string(name) + "' of <" + e->Name() + "> must be " + std::to_string(n) +
                                  " number" + (n > 1 ? "s" : "") + ", not '" + text + "'");
    return out;
  }

  Vec3 vec3(const XMLElement* e, const char* name, const Vec3& fallback) const {
    const char* v = e ? e->Attribute(name) : nullptr;
    if (!v) return fallback;
    const auto n = numbers(e, name, v, 3);
    return {n[0], n[1], n[2]};
  }

  double number(const XMLElement* e, const char* name, double fallback) const {
    const char* v = e ? e->Attribute(name) : nullptr;
    if (!v) return fallback;
    return numbers(e, name, v, 1)[0];
  }

  // A pose from xyz/rpy attributes of `e` itself.
  Transform pose_attributes(const XMLElement* e) const {
    if (!e) return {};
    return {rotation_from_rpy(vec3(e, "rpy", Vec3::Zero())), vec3(e, "xyz", Vec3::Zero())};
  }

  // A pose from a nested <origin> if there is one, else from e's own xyz/rpy attributes.
  Transform pose_of(const XMLElement* e) const {
    if (!e) return {};
    if (const XMLElement* o = e->FirstChildElement("origin")) return pose_attributes(o);
    return pose_attributes(e);
  }

  std::string required(const XMLElement* e, const char* name, const std::string& what) const {
    const char* v = e->Attribute(name);
    if (!v || !*v) throw InputError(at(e), what + " needs a '" + name + "' attribute");
    return v;
  }

  const XMLElement* required_child(const XMLElement* e, const char* tag, const std::string& what) const {
    const XMLElement* c = e->FirstChildElement(tag);
    if (!c) throw InputError(at(e), what + " needs a <" + tag + "> element");
    return c;
  }

  // ----- pass 1: index links and joints, check the graph urdfdom would get wrong ------------------
  void index(const XMLElement* robot) {
    for (const XMLElement* e = robot->FirstChildElement("link"); e; e = e->NextSiblingElement("link")) {
      const std::string name = required(e, "name", "<link>");
      if (links_.count(name)) throw InputError(at(e), "link '" + name + "' is defined twice (first at line " +
                                                          std::to_string(links_.at(name).element->GetLineNum()) + ")");
      LinkXml lx;
      lx.element = e;
      lx.inertial = e->FirstChildElement("inertial");
      if (lx.inertial) lx.inertia = lx.inertial->FirstChildElement("inertia");
      for (const char* kind : {"visual", "collision"})
        for (const XMLElement* v = e->FirstChildElement(kind); v; v = v->NextSiblingElement(kind)) {
          const XMLElement* g = v->FirstChildElement("geometry");
          const XMLElement* m = g ? g->FirstChildElement("mesh") : nullptr;
          (std::string(kind) == "visual" ? lx.visual_mesh_lines : lx.collision_mesh_lines).push_back(m ? m->GetLineNum() : 0);
        }
      links_.emplace(name, lx);
      link_order_.push_back(name);
    }
    for (const XMLElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
      const std::string name = required(e, "name", "<joint>");
      if (joint_by_name_.count(name)) throw InputError(at(e), "joint '" + name + "' is defined twice");
      joints_.push_back(e);
      joint_by_name_[name] = e;
    }
  }

  void precheck() {
    if (links_.empty()) throw InputError(at(robot_line_), "<robot> has no <link>");
    std::map<std::string, const XMLElement*> parent_of;
    for (const XMLElement* e : joints_) {
      const std::string name = e->Attribute("name");
      const std::string what = "joint '" + name + "'";
      const std::string type = required(e, "type", what);
      const auto t = joint_type_from_string(type);
      static const std::set<std::string> urdf_types{"revolute", "continuous", "prismatic", "fixed", "floating", "planar"};
      if (!t) throw InputError(at(e), what + " has unknown type '" + type + "' (URDF joints are revolute, continuous, prismatic, fixed, floating or planar)");
      if (!urdf_types.count(type))
        throw InputError(at(e), what + " has type '" + type + "', which URDF joints cannot have; write it as a <loop type=\"" + type + "\"> element");
      const XMLElement* p = required_child(e, "parent", what);
      const XMLElement* c = required_child(e, "child", what);
      const std::string pl = required(p, "link", what + " <parent>");
      const std::string cl = required(c, "link", what + " <child>");
      if (!links_.count(pl)) throw InputError(at(p), what + " names unknown parent link '" + pl + "'");
      if (!links_.count(cl)) throw InputError(at(c), what + " names unknown child link '" + cl + "'");
      if (parent_of.count(cl)) {
        const XMLElement* first = parent_of.at(cl);
        throw InputError(at(e), "link '" + cl + "' has two parents: joint '" + std::string(first->Attribute("name")) +
                                    "' (line " + std::to_string(first->GetLineNum()) + ") and " + what +
                                    "; a link can have only one parent joint, close the loop with a <loop> element instead");
      }
      parent_of[cl] = e;
      if (const XMLElement* a = e->FirstChildElement("axis")) {
        const Vec3 axis = vec3(a, "xyz", Vec3::UnitX());
        if (axis.stableNorm() < 1e-12 && type != "fixed" && type != "floating")
          throw InputError(at(a), what + " has a zero <axis>");
      }
      if (const XMLElement* mimic = e->FirstChildElement("mimic")) {
        const std::string leader = required(mimic, "joint", what + " <mimic>");
        if (!joint_by_name_.count(leader)) throw InputError(at(mimic), what + " <mimic> names unknown joint '" + leader + "'");
      }
    }
    // urdfdom needs exactly one root; say which link is wrong before it fails without a line.
    std::vector<std::string> roots;
    for (const auto& name : link_order_)
      if (!parent_of.count(name)) roots.push_back(name);
    if (roots.empty())
      throw InputError(at(joints_.front()), "the tree joints form a cycle and no link is the root; close kinematic loops with <loop> elements");
    if (roots.size() > 1)
      throw InputError(at(links_.at(roots[1]).element), "link '" + roots[1] + "' has no parent joint, but link '" + roots[0] +
                                                            "' is already the root; every link but one must be the child of a joint");
  }

  // ----- pass 2: the standard part through urdfdom ----------------------------------------------
  class Capture : public console_bridge::OutputHandler {
   public:
    std::vector<std::string> errors, warnings;
    void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
      if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) errors.push_back(text);
      else if (level == console_bridge::CONSOLE_BRIDGE_LOG_WARN) warnings.push_back(text);
    }
  };

  // The line of the first link or joint a urdfdom message names ("[name]" or "'name'").
  int line_of_message(const std::vector<std::string>& messages) const {
    static const std::regex named(R"([\[']([^\]']+)[\]'])");
    for (const auto& m : messages)
      for (auto it = std::sregex_iterator(m.begin(), m.end(), named); it != std::sregex_iterator(); ++it) {
        const std::string n = (*it)[1];
        if (links_.count(n)) return links_.at(n).element->GetLineNum();
        if (joint_by_name_.count(n)) return joint_by_name_.at(n)->GetLineNum();
      }
    return robot_line_;
  }

  static Transform to_transform(const urdf::Pose& p) {
    double x, y, z, w;
    p.rotation.getQuaternion(x, y, z, w);
    return {Quat(w, x, y, z).normalized().toRotationMatrix(), Vec3(p.position.x, p.position.y, p.position.z)};
  }

  GeometrySpec geometry(const urdf::GeometrySharedPtr& g, int mesh_line, const std::string& link) const {
    GeometrySpec out;
    if (!g) throw InputError(at(links_.at(link).element), "link '" + link + "' has a visual or collision without geometry");
    switch (g->type) {
      case urdf::Geometry::BOX: {
        auto b = std::static_pointer_cast<urdf::Box>(g);
        out.kind = GeometrySpec::Kind::Box;
        out.size = {b->dim.x, b->dim.y, b->dim.z};
        break;
      }
      case urdf::Geometry::CYLINDER: {
        auto c = std::static_pointer_cast<urdf::Cylinder>(g);
        out.kind = GeometrySpec::Kind::Cylinder;
        out.radius = c->radius;
        out.length = c->length;
        break;
      }
      case urdf::Geometry::SPHERE: {
        auto s = std::static_pointer_cast<urdf::Sphere>(g);
        out.kind = GeometrySpec::Kind::Sphere;
        out.radius = s->radius;
        break;
      }
      case urdf::Geometry::MESH: {
        auto m = std::static_pointer_cast<urdf::Mesh>(g);
        out.kind = GeometrySpec::Kind::Mesh;
        out.mesh_uri = m->filename;
        out.scale = {m->scale.x, m->scale.y, m->scale.z};
        if (options_.resolve_meshes) {
          std::vector<std::string> path = options_.package_path;
          for (auto& p : default_package_path()) path.push_back(p);
          std::vector<std::string> searched;
          std::optional<std::string> found;
          try {
            found = resolve_resource(m->filename, base_dir_, path, &searched);
          } catch (const std::invalid_argument& e) {
            throw InputError(at(mesh_line), "link '" + link + "': mesh " + e.what());
          }
          if (!found) {
            std::string list;
            for (size_t i = 0; i < searched.size() && i < 3; ++i) list += (i ? ", " : "") + searched[i];
            if (searched.size() > 3) list += ", ...";
            throw InputError(at(mesh_line), "link '" + link + "': mesh file '" + m->filename + "' does not exist (looked for " + list + ")");
          }
          out.mesh_path = *found;
        }
        break;
      }
    }
    return out;
  }

  void read_standard(const std::string& xml, RobotSpec& spec) {
    Capture capture;
    console_bridge::useOutputHandler(&capture);
    urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
    if (!model) {
      const std::string first = capture.errors.empty() ? "urdfdom could not read the model" : capture.errors.front();
      throw InputError(at(line_of_message(capture.errors)), first);
    }
    for (const auto& w : capture.warnings) diag_.warn(at(line_of_message({w})), w);

    for (const auto& name : link_order_) {
      const LinkXml& lx = links_.at(name);
      const urdf::LinkConstSharedPtr link = model->getLink(name);
      LinkSpec ls;
      ls.name = name;
      ls.where = at(lx.element);
      if (link->inertial) {
        InertialSpec in;
        const auto& i = *link->inertial;
        in.X_LI = to_transform(i.origin);
        in.mass = i.mass;
        in.inertia << i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz;
        in.where = at(lx.inertia ? lx.inertia : lx.inertial);
        ls.inertial = in;
      }
      auto visuals = [&](const auto& array, const std::vector<int>& mesh_lines, std::vector<VisualSpec>& out) {
        for (size_t k = 0; k < array.size(); ++k) {
          const auto& v = array[k];
          VisualSpec vs;
          vs.name = v->name;
          vs.X_LV = to_transform(v->origin);
          vs.geometry = geometry(v->geometry, k < mesh_lines.size() ? mesh_lines[k] : lx.element->GetLineNum(), name);
          if constexpr (requires { v->material; }) {
            if (v->material) {
              vs.material.name = v->material->name;
              const auto& c = v->material->color;
              vs.material.rgba = {c.r, c.g, c.b, c.a};
              vs.material.has_color = true;
              vs.material.texture = v->material->texture_filename;
            }
          }
          out.push_back(std::move(vs));
        }
      };
      visuals(link->visual_array, lx.visual_mesh_lines, ls.visuals);
      visuals(link->collision_array, lx.collision_mesh_lines, ls.collisions);
      spec.links.push_back(std::move(ls));
    }

    for (const XMLElement* e : joints_) {
      const std::string name = e->Attribute("name");
      const urdf::JointConstSharedPtr j = model->getJoint(name);
      JointSpec js;
      js.name = name;
      js.where = at(e);
      js.spelling = "joint";
      js.type = *joint_type_from_string(required(e, "type", "joint"));
      js.parent = j->parent_link_name;
      js.child = j->child_link_name;
      js.X_PJ = to_transform(j->parent_to_joint_origin_transform);
      js.axis = {j->axis.x, j->axis.y, j->axis.z};
      if (j->limits) js.limits = JointLimitsSpec{j->limits->lower, j->limits->upper, j->limits->effort, j->limits->velocity};
      if (j->dynamics) {
        js.damping = j->dynamics->damping;
        js.friction = j->dynamics->friction;
      }
      if (const char* ind = e->Attribute("independent")) js.independent = std::string(ind) == "true";
      if (j->mimic) {
        CouplingSpec c;
        c.name = name;
        c.where = at(e->FirstChildElement("mimic"));
        c.spelling = "mimic";
        c.leader_joint = j->mimic->joint_name;
        c.follower_joint = name;
        c.ratio = j->mimic->multiplier;
        c.offset = j->mimic->offset;
        spec.couplings.push_back(c);
      }
      spec.joints.push_back(std::move(js));
    }
  }

  // ----- pass 3: loop closures and couplings ----------------------------------------------------
  JointType loop_type(const XMLElement* e, const std::string& what, const char* fallback) const {
    const std::string type = attr_or(e, "type", fallback ? fallback : "");
    if (type.empty()) throw InputError(at(e), what + " needs a 'type' attribute");
    const auto t = joint_type_from_string(type);
    if (!t)
      throw InputError(at(e), what + " has unknown type '" + type +
                                  "' (loops are revolute, continuous, prismatic, fixed, planar, spherical, ball, universal, cylindrical or distance)");
    return *t;
  }

  void read_axes(const XMLElement* e, JointSpec& j) const {
    if (const XMLElement* a = e->FirstChildElement("axis")) {
      j.axis = vec3(a, "xyz", Vec3::UnitX());
      if (j.axis.stableNorm() < 1e-12 && j.type != JointType::Spherical && j.type != JointType::Fixed && j.type != JointType::Distance)
        throw InputError(at(a), (j.is_loop ? "loop '" : "joint '") + j.name + "' has a zero <axis>");
    }
    if (const XMLElement* a = e->FirstChildElement("axis2")) {
      j.axis2 = vec3(a, "xyz", Vec3::UnitY());
      if (j.axis2->stableNorm() < 1e-12) throw InputError(at(a), "loop '" + j.name + "' has a zero <axis2>");
    }
    if (j.type == JointType::Universal && !j.axis2)
      throw InputError(at(e), "universal loop '" + j.name + "' needs an <axis2> element (its second axis)");
    if (const XMLElement* l = e->FirstChildElement("length")) j.length = number(l, "value", 0.0);
    if (j.type == JointType::Distance && !e->FirstChildElement("length"))
      throw InputError(at(e), "distance loop '" + j.name + "' needs a <length value=\"...\"/> element");
    if (const XMLElement* l = e->FirstChildElement("limit"))
      j.limits = JointLimitsSpec{number(l, "lower", 0.0), number(l, "upper", 0.0), number(l, "effort", 0.0), number(l, "velocity", 0.0)};
    if (const XMLElement* d = e->FirstChildElement("dynamics")) {
      j.damping = number(d, "damping", 0.0);
      j.friction = number(d, "friction", 0.0);
    }
  }

  std::string link_attr(const XMLElement* e, const char* attr, const std::string& what) const {
    const std::string l = required(e, attr, what);
    if (!links_.count(l)) throw InputError(at(e), what + " names unknown link '" + l + "'");
    return l;
  }

  JointSpec loop_record(const XMLElement* e, const std::string& tag, const char* default_type) const {
    JointSpec j;
    j.is_loop = true;
    j.spelling = tag;
    j.where = at(e);
    j.name = attr_or(e, "name", "");
    if (j.name.empty()) throw InputError(at(e), "<" + tag + "> needs a 'name' attribute");
    j.type = loop_type(e, tag == "loop" ? "loop '" + j.name + "'" : "<" + tag + "> '" + j.name + "'", default_type);
    return j;
  }

  // A force element's point on a link: the child <tag link="…"><origin xyz/></tag> of e.
  std::pair<std::string, Vec3> read_link_point(const XMLElement* e, const char* tag, const std::string& what) const {
    const XMLElement* c = required_child(e, tag, what);
    return {link_attr(c, "link", what + " <" + tag + ">"), pose_of(c).p};
  }

  // The two link points of spring-dampers and bump stops (<predecessor>, <successor>).
  template <class Element>
  void read_point_pair(const XMLElement* e, const std::string& what, Element& out) const {
    std::tie(out.predecessor, out.p_P) = read_link_point(e, "predecessor", what);
    std::tie(out.successor, out.p_S) = read_link_point(e, "successor", what);
  }

  void read_extensions(const XMLElement* robot, RobotSpec& spec) const {
    for (const XMLElement* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "loop" || tag == "constraint") {
        // Canonical <loop>, and the URDF+ draft <constraint type="position"> (point coincidence).
        JointSpec j;
        if (tag == "constraint") {
          const std::string type = attr_or(e, "type", "");
          j.is_loop = true;
          j.spelling = tag;
          j.where = at(e);
          j.name = required(e, "name", "<constraint>");
          if (type != "position")
            throw InputError(at(e), "<constraint> '" + j.name + "' has unknown type '" + type + "' (only type=\"position\" is known)");
          j.type = JointType::Spherical;
        } else {
          j = loop_record(e, tag, nullptr);
        }
        const std::string what = (tag == "loop" ? "loop '" : "<constraint> '") + j.name + "'";
        const XMLElement* p = required_child(e, "predecessor", what);
        const XMLElement* s = required_child(e, "successor", what);
        j.parent = link_attr(p, "link", what + " <predecessor>");
        j.child = link_attr(s, "link", what + " <successor>");
        j.X_PJ = pose_of(p);
        j.X_CJ = pose_of(s);
        if (const char* ind = e->Attribute("independent")) j.independent = std::string(ind) == "true";
        read_axes(e, j);
        spec.loops.push_back(std::move(j));
      } else if (tag == "loop_joint") {
        JointSpec j = loop_record(e, tag, nullptr);
        const std::string what = "<loop_joint> '" + j.name + "'";
        const XMLElement* l1 = required_child(e, "link1", what);
        const XMLElement* l2 = required_child(e, "link2", what);
        j.parent = link_attr(l1, "link", what + " <link1>");
        j.child = link_attr(l2, "link", what + " <link2>");
        j.X_PJ = pose_of(l1);
        j.X_CJ = pose_of(l2);
        read_axes(e, j);
        spec.loops.push_back(std::move(j));
      } else if (tag == "loop_constraint") {
        JointSpec j = loop_record(e, tag, "spherical");
        const std::string what = "<loop_constraint> '" + j.name + "'";
        const XMLElement* p = required_child(e, "parent", what);
        const XMLElement* c = required_child(e, "child", what);
        j.parent = link_attr(p, "link", what + " <parent>");
        j.child = link_attr(c, "link", what + " <child>");
        const XMLElement* po = e->FirstChildElement("parent_origin");
        const XMLElement* co = e->FirstChildElement("child_origin");
        j.X_PJ = po ? pose_attributes(po) : pose_of(p);
        j.X_CJ = co ? pose_attributes(co) : pose_of(c);
        read_axes(e, j);
        spec.loops.push_back(std::move(j));
      } else if (tag == "drake:ball_constraint") {
        JointSpec j;
        j.is_loop = true;
        j.spelling = tag;
        j.where = at(e);
        j.type = JointType::Spherical;
        const XMLElement* a = required_child(e, "drake:ball_constraint_body_A", "<drake:ball_constraint>");
        const XMLElement* b = required_child(e, "drake:ball_constraint_body_B", "<drake:ball_constraint>");
        j.parent = link_attr(a, "name", "<drake:ball_constraint_body_A>");
        j.child = link_attr(b, "name", "<drake:ball_constraint_body_B>");
        j.name = attr_or(e, "name", "ball_" + j.parent + "_" + j.child);
        const XMLElement* pa = e->FirstChildElement("drake:ball_constraint_p_AP");
        const XMLElement* pb = e->FirstChildElement("drake:ball_constraint_p_BQ");
        if (pa) j.X_PJ.p = vec3(pa, "value", Vec3::Zero());
        if (pb) j.X_CJ.p = vec3(pb, "value", Vec3::Zero());
        spec.loops.push_back(std::move(j));
      } else if (tag == "spring_damper") {
        SpringDamperSpec sd;
        sd.where = at(e);
        sd.name = required(e, "name", "<spring_damper>");
        read_point_pair(e, "spring_damper '" + sd.name + "'", sd);
        sd.stiffness = number(e, "stiffness", 0.0);
        sd.damping = number(e, "damping", 0.0);
        sd.free_length = number(e, "free_length", 0.0);
        sd.degressivity = number(e, "damping_degressivity", 0.0);
        spec.spring_dampers.push_back(sd);
      } else if (tag == "bump_stop") {
        BumpStopSpec bs;
        bs.where = at(e);
        bs.name = required(e, "name", "<bump_stop>");
        read_point_pair(e, "bump_stop '" + bs.name + "'", bs);
        bs.stiffness = number(e, "stiffness", 0.0);
        required(e, "min_length", "<bump_stop> '" + bs.name + "'");
        required(e, "max_length", "<bump_stop> '" + bs.name + "'");
        bs.min_length = number(e, "min_length", 0.0);
        bs.max_length = number(e, "max_length", 0.0);
        spec.bump_stops.push_back(bs);
      } else if (tag == "antiroll_bar") {
        AntiRollBarSpec a;
        a.where = at(e);
        a.name = required(e, "name", "<antiroll_bar>");
        const std::string what = "antiroll_bar '" + a.name + "'";
        a.frame = link_attr(required_child(e, "frame", what), "link", what + " <frame>");
        std::tie(a.left, a.p_L) = read_link_point(e, "left", what);
        std::tie(a.right, a.p_R) = read_link_point(e, "right", what);
        required(e, "stiffness", "<antiroll_bar> '" + a.name + "'");
        a.stiffness = number(e, "stiffness", 0.0);
        spec.antiroll_bars.push_back(a);
      } else if (tag == "tire") {
        TireSpec t;
        t.where = at(e);
        t.name = required(e, "name", "<tire>");
        const std::string what = "<tire> '" + t.name + "'";
        t.link = link_attr(e, "link", what);
        required(e, "radius", what);
        t.radius = number(e, "radius", 0.0);
        t.width = number(e, "width", 0.0);
        if (const XMLElement* o = e->FirstChildElement("origin")) t.center = pose_attributes(o).p;
        if (const XMLElement* a = e->FirstChildElement("axis")) t.axis = vec3(a, "xyz", Vec3::UnitY());
        for (const XMLElement* g = e->FirstChildElement(); g; g = g->NextSiblingElement()) {
          const std::string gt = g->Name();
          if (gt == "origin" || gt == "axis") continue;
          auto& group = t.groups[gt];
          t.group_where[gt] = at(g);
          for (const tinyxml2::XMLAttribute* at_ = g->FirstAttribute(); at_; at_ = at_->Next())
            group[at_->Name()] = numbers(g, at_->Name(), at_->Value(), 1)[0];
        }
        spec.tires.push_back(std::move(t));
      } else if (tag == "driver") {
        DriverSpec d;
        d.where = at(e);
        d.name = required(e, "name", "<driver>");
        d.joint = required(e, "joint", "<driver> '" + d.name + "'");
        spec.drivers.push_back(d);
      } else if (tag == "coupling") {
        CouplingSpec c;
        c.spelling = "coupling";
        c.where = at(e);
        c.name = required(e, "name", "<coupling>");
        const std::string what = "coupling '" + c.name + "'";
        c.leader_link = link_attr(required_child(e, "predecessor", what), "link", what + " <predecessor>");
        c.follower_link = link_attr(required_child(e, "successor", what), "link", what + " <successor>");
        c.ratio = number(required_child(e, "ratio", what), "value", 1.0);
        if (const XMLElement* o = e->FirstChildElement("offset")) c.offset = number(o, "value", 0.0);
        spec.couplings.push_back(c);
      }
    }
  }
};

std::string read_file(const std::string& path) { return read_regular_file(path); }

}  // namespace

RobotSpec parse_urdf_string(const std::string& xml, const std::string& file, const std::string& base_dir,
                            const UrdfOptions& options, Diagnostics& diagnostics) {
  return Reader(file, base_dir, options, diagnostics).read(xml);
}

RobotSpec parse_urdf_file(const std::string& path, const UrdfOptions& options, Diagnostics& diagnostics) {
  const std::string xml = read_file(path);
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return parse_urdf_string(xml, path, dir.empty() ? "." : dir, options, diagnostics);
}

Model load_model(const std::string& path, const UrdfOptions& options, Diagnostics& diagnostics) {
  RobotSpec spec = parse_urdf_file(path, options, diagnostics);
  Model model = build_model(spec, diagnostics);
  if (options.strict && !diagnostics.warnings.empty()) {
    const auto& w = diagnostics.warnings.front();
    throw InputError(w.where, w.message + " (an error with --strict)");
  }
  return model;
}

}  // namespace loopsim
