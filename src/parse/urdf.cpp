// The one translation unit that includes urdfdom and tinyxml2 (DESIGN.md §7.5).
#include "parse/urdf.hpp"

#include "common/text.hpp"
#include "io/files.hpp"

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <tuple>

#include "dynamics/force_element.hpp"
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
      {"constraint", {{"name", "type"}, {"predecessor", "successor", "ratio", "offset", "parent", "child", "parent_origin",
                                          "child_origin", "parent_axis", "child_axis"}}},
      {"constraint>parent", {{"link"}, {}}},
      {"constraint>child", {{"link"}, {}}},
      {"parent_axis", {{"xyz"}, {}}},
      {"child_axis", {{"xyz"}, {}}},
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
      {"spring_damper", {{"name", "stiffness", "damping", "damping_degressivity", "free_length"},
                         {"predecessor", "successor", "force_deflection", "force_velocity"}}},
      {"force_deflection", {{"polynomial", "table"}, {}}},
      {"force_velocity", {{"polynomial", "table"}, {}}},
      {"bump_stop", {{"name", "stiffness", "min_length", "max_length"}, {"predecessor", "successor", "force_deflection"}}},
      {"bump_stop>force_deflection", {{"polynomial", "table", "end"}, {}}},
      {"antiroll_bar", {{"name", "stiffness"}, {"frame", "left", "right"}}},
      {"antiroll_bar>frame", {{"link"}, {}}},
      {"antiroll_bar>left", {{"link"}, {"origin"}}},
      {"antiroll_bar>right", {{"link"}, {"origin"}}},
      {"tire", {{"name", "link", "radius", "width"}, {"origin", "axis", "vertical", "rolling_resistance", "cornering", "bilinear", "fiala", "pacejka", "ua", "longitudinal"}}},
      {"vertical", {{"stiffness", "damping"}, {}}},
      {"rolling_resistance", {{"coefficient"}, {}}},
      {"cornering", {{"nominal_load", "c1", "c2"}, {}}},
      {"bilinear", {{"mu", "alpha1", "slope2"}, {}}},
      {"fiala", {{"umax", "umin", "cslip"}, {}}},
      {"pacejka", {{"fz0", "pcy1", "pdy1", "pdy2", "pey1", "pey2", "pky1", "pky2"}, {}}},
      {"ua", {{"calpha", "cslip", "umax", "umin", "relaxation_length"}, {}}},
      {"longitudinal", {{"stiffness", "mu"}, {}}},
      {"driver", {{"name", "joint"}, {}}},
      {"offset", {{"value"}, {}}},
      {"transmission", {{}, {}, true}},
      {"gazebo", {{}, {}, true}},
  };
  return s;
}

// The schema with the elements that the force elements' kinds read (model/model_element.hpp):
// each kind's tag is a child of <robot>, with its attributes (and `name`) and its children's.
const std::map<std::string, ElementSchema>& full_schema() {
  static const std::map<std::string, ElementSchema> s = [] {
    std::map<std::string, ElementSchema> out = schema();
    for (const ModelElementKind* kind : model_element_kinds()) {
      const std::string tag(kind->tag());
      const ElementShape shape = kind->shape();
      out["robot"].children.insert(tag);
      ElementSchema& es = out["robot>" + tag];
      es.attributes.insert("name");
      es.attributes.insert(shape.attributes.begin(), shape.attributes.end());
      for (const ElementShape::Child& c : shape.children) {
        es.children.insert(c.tag);
        out[tag + ">" + c.tag].attributes.insert(c.attributes.begin(), c.attributes.end());
      }
    }
    return out;
  }();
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
  const auto& s = full_schema();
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
  std::vector<const XMLElement*> second_parent_;  // joints whose child already has a parent: loops
  std::map<std::string, const XMLElement*> joint_by_name_;

  SourceLocation at(int line) const { return {file_, line}; }
  SourceLocation at(const XMLElement* e) const { return {file_, e ? e->GetLineNum() : robot_line_}; }

  // ----- schema --------------------------------------------------------------------------------
  void note_unknown(const std::string& key, int line, std::string what) {
    auto [it, fresh] = unknown_.try_emplace(key, Unknown{line, 0, std::move(what)});
    ++it->second.count;
  }

  // An unknown element whose name says it closes a loop (or couples joints) is named as such.
  static std::string closure_hint(const std::string& tag) {
    std::string t = tag;
    for (char& c : t) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    for (const char* word : {"loop", "constraint", "closure", "closed", "bushing", "coupl"})
      if (t.find(word) != std::string::npos) return ": it looks like a loop closure or coupling, which is not read (the loop stays open)";
    return "";
  }

  void check_schema(const XMLElement* e, const std::string& parent) {
    const std::string tag = e->Name();
    const ElementSchema* s = find_schema(parent, tag);
    if (!s) {
      note_unknown(parent + ">" + tag, e->GetLineNum(), "unknown element <" + tag + "> in <" + parent + "> is ignored" + closure_hint(tag));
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
                     std::string("unknown element <") + c->Name() + "> in <" + tag + "> is ignored" + closure_hint(c->Name()));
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

  // The whitespace-separated finite numbers of an attribute; `expected` says what it must hold.
  std::vector<double> number_list(const XMLElement* e, const char* name, const std::string& text, const std::string& expected) const {
    std::istringstream s(text);
    std::vector<double> out;
    std::string token;
    while (s >> token) {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0' || !std::isfinite(v))
        throw InputError(at(e), "attribute '" + std::string(name) + "' of <" + e->Name() + "> must be " + expected + ", not '" + text + "'");
      out.push_back(v);
    }
    return out;
  }

  std::vector<double> numbers(const XMLElement* e, const char* name, const std::string& text, size_t n) const {
    const std::vector<double> out =
        number_list(e, name, text, std::to_string(n) + " finite number" + (n > 1 ? "s" : ""));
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

  // <force_deflection|force_velocity polynomial="c1 c2 ..."/> or table="x0 F0 x1 F1 ...".
  Curve curve(const XMLElement* e, const char* x_name) const {
    Curve out;
    if (!e) return out;
    const char* poly = e->Attribute("polynomial");
    const char* table = e->Attribute("table");
    const std::string what = std::string("<") + e->Name() + ">";
    if (!poly == !table) throw InputError(at(e), what + " needs exactly one of 'polynomial' (c1 c2 ...) and 'table' (" + x_name + " force ...)");
    auto list = [&](const char* name, const char* text) { return number_list(e, name, text, "finite numbers"); };
    if (poly) {
      out.kind = Curve::Kind::Polynomial;
      out.c = list("polynomial", poly);
      if (out.c.empty()) throw InputError(at(e), "attribute 'polynomial' of " + what + " needs at least c1 (F = c1 x + c2 x² + ...)");
      return out;
    }
    const std::vector<double> v = list("table", table);
    if (v.size() < 4 || v.size() % 2)
      throw InputError(at(e), "attribute 'table' of " + what + " needs pairs '" + x_name + " force', at least two, not " +
                                  std::to_string(v.size()) + " numbers");
    out.kind = Curve::Kind::Table;
    for (size_t i = 0; i < v.size(); i += 2) {
      if (!out.x.empty() && !(v[i] > out.x.back()))
        throw InputError(at(e), "attribute 'table' of " + what + ": the " + x_name + " values must increase (row " +
                                    std::to_string(i / 2 + 1) + ")");
      out.x.push_back(v[i]);
      out.y.push_back(v[i + 1]);
    }
    return out;
  }

  // A bump stop's <force_deflection end="compression|extension|both"> laws (both by default): the
  // force against the penetration, zero at contact (a table's first row is 0 0) and never pulling.
  void read_bump_stop_laws(const XMLElement* e, BumpStopSpec& bs) const {
    const std::string what = "bump_stop '" + bs.name + "'";
    for (const XMLElement* f = e->FirstChildElement("force_deflection"); f; f = f->NextSiblingElement("force_deflection")) {
      const std::string end = attr_or(f, "end", "both");
      if (end != "both" && end != "compression" && end != "extension")
        throw InputError(at(f), what + " <force_deflection> end must be 'compression', 'extension' or 'both', not '" + end + "'");
      const Curve law = curve(f, "penetration");
      if (law.kind == Curve::Kind::Table) {
        if (law.x.front() != 0.0 || law.y.front() != 0.0)
          throw InputError(at(f), what + " <force_deflection> table must start at '0 0' (no force at contact)");
        for (size_t i = 0; i < law.y.size(); ++i)
          if (law.y[i] < 0.0)
            throw InputError(at(f), what + " <force_deflection> table: a stop pushes, its force must be >= 0 (row " + std::to_string(i + 1) + ")");
      }
      for (const char* side : {"compression", "extension"}) {
        if (end != "both" && end != side) continue;
        Curve& slot = std::string(side) == "compression" ? bs.compression_law : bs.extension_law;
        if (!slot.empty()) throw InputError(at(f), what + " has two <force_deflection> laws for its " + side + " end");
        slot = law;
      }
    }
    if (e->Attribute("stiffness") && !bs.compression_law.empty() && !bs.extension_law.empty())
      throw InputError(at(e), what + " has 'stiffness' and a <force_deflection> law at both ends; give one");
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
        // URDF allows one parent (urdfdom silently keeps the last one). The later joint is what
        // closes the loop: it is read as a loop closure with the same frames, and said so.
        const XMLElement* first = parent_of.at(cl);
        if (type == "floating")
          throw InputError(at(e), "link '" + cl + "' has two parents: joint '" + std::string(first->Attribute("name")) +
                                      "' (line " + std::to_string(first->GetLineNum()) + ") and floating " + what +
                                      ", which constrains nothing; remove it");
        diag_.warn(at(e), "link '" + cl + "' is the child of two joints, '" + std::string(first->Attribute("name")) + "' (line " +
                              std::to_string(first->GetLineNum()) + ") and '" + name + "'; URDF allows one parent: " + what +
                              " is read as a loop closure (type " + type + ") between '" + pl + "' and '" + cl + "'");
        second_parent_.push_back(e);
      } else {
        parent_of[cl] = e;
      }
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
  bool is_second_parent(const XMLElement* e) const {
    return std::find(second_parent_.begin(), second_parent_.end(), e) != second_parent_.end();
  }

  // The document urdfdom reads: tinyxml2's own reading of it, printed again, without the joints
  // read as loops (urdfdom would give their children a second parent by overwriting the first).
  // urdfdom parses with tinyxml (version 1), which decodes some text differently from tinyxml2
  // (a character reference such as &#233; becomes one Latin-1 byte, a bare '&' is read differently), so
  // the raw file could give urdfdom names this reader never saw (tests/fuzz/fuzz_urdf found the
  // crash). The printed form has only the five predefined entities and UTF-8, read alike by both.
  static constexpr const char* kUnnamedMaterial = "loopsim: unnamed material at line ";

  std::string for_urdfdom(const std::string& xml) const {
    std::set<std::string> names;
    for (const XMLElement* e : second_parent_) names.insert(e->Attribute("name"));
    tinyxml2::XMLDocument doc;
    doc.Parse(xml.c_str(), xml.size());
    XMLElement* robot = doc.RootElement();
    for (XMLElement* e = robot->FirstChildElement("joint"); e;) {
      XMLElement* next = e->NextSiblingElement("joint");
      if (const char* n = e->Attribute("name"); n && names.count(n)) robot->DeleteChild(e);
      e = next;
    }
    // A <visual>'s <material> without a name: the URDF spec asks for one and urdfdom drops the
    // whole <visual> without it, while Drake (its four-bar example, for one) reads the color. It is
    // given a name here that read_standard recognises and clears, and a warning.
    for (XMLElement* link = robot->FirstChildElement("link"); link; link = link->NextSiblingElement("link"))
      for (XMLElement* v = link->FirstChildElement("visual"); v; v = v->NextSiblingElement("visual"))
        if (XMLElement* m = v->FirstChildElement("material"); m && !m->Attribute("name")) {
          m->SetAttribute("name", (kUnnamedMaterial + std::to_string(m->GetLineNum())).c_str());
          diag_.warn(at(m), "link '" + std::string(link->Attribute("name") ? link->Attribute("name") : "") +
                                "': a <material> without a name (URDF requires one); its color is used, as Drake reads it");
        }
    tinyxml2::XMLPrinter printer;
    doc.Print(&printer);
    return printer.CStr();
  }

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
            const std::string what = "link '" + link + "': mesh file '" + m->filename + "' does not exist (looked for " + list + ")";
            if (options_.missing_mesh_is_error) throw InputError(at(mesh_line), what);
            // No mesh is needed for the DOF or a simulation; rendering draws a stand-in.
            diag_.warn(at(mesh_line), what + "; not needed without rendering, drawn as a stand-in box when rendering");
          } else {
            out.mesh_path = *found;
          }
        }
        break;
      }
    }
    return out;
  }

  void read_standard(const std::string& xml, RobotSpec& spec) {
    Capture capture;
    console_bridge::useOutputHandler(&capture);
    urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(for_urdfdom(xml));
    console_bridge::restorePreviousOutputHandler();
    // urdfdom's links own their children (shared_ptr): a joint whose child is its own parent makes
    // a link own itself, and the model is never freed (tests/fuzz/fuzz_urdf found the leak). The
    // links' pointers are cleared when this function ends, by return or by an InputError.
    struct ReleaseTree {
      const urdf::ModelInterfaceSharedPtr& model;
      ~ReleaseTree() {
        if (model)
          for (auto& entry : model->links_)
            if (entry.second) entry.second->clear();
      }
    } release{model};
    if (!model) {
      const std::string first = capture.errors.empty() ? "urdfdom could not read the model" : capture.errors.front();
      throw InputError(at(line_of_message(capture.errors)), first);
    }
    for (const auto& w : capture.warnings) diag_.warn(at(line_of_message({w})), w);

    for (const auto& name : link_order_) {
      const LinkXml& lx = links_.at(name);
      const urdf::LinkConstSharedPtr link = model->getLink(name);
      if (!link) throw InputError(at(lx.element), "link '" + name + "': urdfdom read no link of this name");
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
              vs.material.name = v->material->name.rfind(kUnnamedMaterial, 0) == 0 ? std::string() : v->material->name;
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
      // urdfdom drops a <visual> it cannot read (a <geometry> without a shape, for one) with only a
      // console message: it is nothing to simulate, but a user sees an empty picture. Say so.
      if (link->visual_array.size() < lx.visual_mesh_lines.size())
        diag_.warn(at(lx.element), "link '" + name + "': " +
                                       std::to_string(lx.visual_mesh_lines.size() - link->visual_array.size()) + " of " +
                                       std::to_string(lx.visual_mesh_lines.size()) +
                                       " <visual> elements were not read by urdfdom and are not drawn (urdfdom refuses, "
                                       "for one, a <geometry> without a shape)");
      spec.links.push_back(std::move(ls));
    }

    for (const XMLElement* e : joints_) {
      if (is_second_parent(e)) continue;
      const std::string name = e->Attribute("name");
      const urdf::JointConstSharedPtr j = model->getJoint(name);
      if (!j) throw InputError(at(e), "joint '" + name + "': urdfdom read no joint of this name");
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
    if ((j.type == JointType::Distance || j.type == JointType::RevoluteSpherical) && !e->FirstChildElement("length"))
      throw InputError(at(e), std::string(to_string(j.type)) + " loop '" + j.name + "' needs a <length value=\"...\"/> element");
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

  // ----- the other closure spellings -----------------------------------------------------------
  // The older URDF+ transmission: q(successor's joint) = ratio · q(predecessor's joint) + offset.
  void read_rolling(const XMLElement* e, RobotSpec& spec) const {
    read_coupling(e, "rolling", "<constraint type=\"rolling\">", spec);
  }

  // <coupling> and <constraint type="rolling">: <predecessor link>, <successor link>, <ratio value>,
  // optional <offset value>.
  void read_coupling(const XMLElement* e, const std::string& spelling, const std::string& element, RobotSpec& spec) const {
    CouplingSpec c;
    c.spelling = spelling;
    c.where = at(e);
    c.name = required(e, "name", element);
    const std::string what = (spelling == "coupling" ? std::string("coupling") : element) + " '" + c.name + "'";
    c.leader_link = link_attr(required_child(e, "predecessor", what), "link", what + " <predecessor>");
    c.follower_link = link_attr(required_child(e, "successor", what), "link", what + " <successor>");
    c.ratio = number(required_child(e, "ratio", what), "value", 1.0);
    if (const XMLElement* o = e->FirstChildElement("offset")) c.offset = number(o, "value", 0.0);
    spec.couplings.push_back(c);
  }

  // The closure proposed to urdfdom: frames <parent_origin> in the parent link and <child_origin>
  // in the child link coincide, except for the motion about/along <parent_axis> (in the parent's
  // constraint frame); a universal joint's second axis is <child_axis>, fixed in the child.
  void read_urdfdom_constraint(const XMLElement* e, RobotSpec& spec) {
    JointSpec j;
    j.is_loop = true;
    j.spelling = "urdfdom constraint";
    j.where = at(e);
    j.name = required(e, "name", "<constraint>");
    const std::string what = "<constraint> '" + j.name + "'";
    std::string type = required(e, "type", what);
    const std::string written = type;
    if (type.size() > 6 && type.compare(type.size() - 6, 6, "_joint") == 0) type.resize(type.size() - 6);
    if (type == "link") {
      // The proposal names a cut link but defines no equations for it: say so instead of guessing.
      diag_.warn(at(e), what + " has type 'link', which the urdfdom proposal does not define equations for: "
                               "not read, the loop stays open (write it as a <loop> of the joint the link makes)");
      return;
    }
    static const std::set<std::string> known{"revolute", "continuous", "prismatic", "universal", "spherical", "fixed"};
    if (!known.count(type))
      throw InputError(at(e), what + " has unknown type '" + written + "' (revolute, prismatic, universal or spherical, optionally with '_joint')");
    j.type = *joint_type_from_string(type);
    const XMLElement* p = required_child(e, "parent", what);
    const XMLElement* c = required_child(e, "child", what);
    j.parent = link_attr(p, "link", what + " <parent>");
    j.child = link_attr(c, "link", what + " <child>");
    j.X_PJ = pose_attributes(e->FirstChildElement("parent_origin"));
    j.X_CJ = pose_attributes(e->FirstChildElement("child_origin"));
    if (const XMLElement* a = e->FirstChildElement("parent_axis")) j.axis = vec3(a, "xyz", Vec3::UnitX());
    if (j.type == JointType::Universal) {
      const XMLElement* a2 = e->FirstChildElement("child_axis");
      if (!a2) throw InputError(at(e), "universal " + what + " needs a <child_axis> element (its second axis)");
      j.axis2 = vec3(a2, "xyz", Vec3::UnitY());
    }
    if (j.type != JointType::Spherical && j.type != JointType::Fixed && j.axis.norm() < 1e-12)
      throw InputError(at(e->FirstChildElement("parent_axis")), what + " has a zero <parent_axis>");
    spec.loops.push_back(std::move(j));
  }

  // A <joint> whose child link already has a parent joint: the same frames as a tree joint (the
  // joint frame at <origin> in the parent, the child's link frame on it at zero displacement).
  void read_second_parent(const XMLElement* e, RobotSpec& spec) const {
    JointSpec j;
    j.is_loop = true;
    j.spelling = "second parent joint";
    j.where = at(e);
    j.name = e->Attribute("name");
    j.type = *joint_type_from_string(e->Attribute("type"));
    j.parent = e->FirstChildElement("parent")->Attribute("link");
    j.child = e->FirstChildElement("child")->Attribute("link");
    j.X_PJ = pose_of(e);
    read_axes(e, j);
    spec.loops.push_back(std::move(j));
  }

  // World poses of the links at the file's zero pose (every tree joint at zero displacement).
  const std::map<std::string, Transform>& zero_pose(const RobotSpec& spec) {
    if (!zero_pose_.empty()) return zero_pose_;
    std::map<std::string, const JointSpec*> parent;
    for (const auto& j : spec.joints) parent[j.child] = &j;
    std::function<Transform(const std::string&, int)> pose = [&](const std::string& link, int depth) -> Transform {
      if (auto it = zero_pose_.find(link); it != zero_pose_.end()) return it->second;
      const auto it = parent.find(link);
      const Transform X = (it == parent.end() || depth > 100000) ? Transform{} : pose(it->second->parent, depth + 1) * it->second->X_PJ;
      zero_pose_[link] = X;
      return X;
    };
    for (const auto& l : spec.links) pose(l.name, 0);
    return zero_pose_;
  }

  // Text of a child element of an SDF element (<parent>L</parent>).
  std::string sdf_text(const XMLElement* e, const char* tag, const std::string& what) const {
    const XMLElement* c = required_child(e, tag, what);
    const char* t = c->GetText();
    std::string v = t ? t : "";
    v.erase(0, v.find_first_not_of(" \t\r\n"));
    v.erase(v.find_last_not_of(" \t\r\n") + 1);
    if (v.empty()) throw InputError(at(c), what + " <" + tag + "> is empty");
    return v;
  }

  std::vector<double> sdf_numbers(const XMLElement* e, size_t n) const {
    const std::string text = e->GetText() ? e->GetText() : "";
    std::istringstream in(text);
    std::vector<double> out;
    std::string token;
    while (in >> token) {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) out.assign(n + 1, 0.0);  // reported below
      out.push_back(v);
    }
    if (out.size() != n)
      throw InputError(at(e), "<" + std::string(e->Name()) + "> must be " + std::to_string(n) + " finite numbers, not '" + text + "'");
    return out;
  }

  // Gazebo's closure: an SDF joint inside <gazebo>. Its <pose> is the joint frame in the child
  // link's frame (SDF convention); the parent's frame is where that frame is at the file's zero
  // pose. <axis><xyz> is in the joint frame (or the model frame with use_parent_model_frame or
  // expressed_in="__model__", SDF 1.5-1.7).
  void read_gazebo_joint(const XMLElement* e, RobotSpec& spec) {
    const std::string name = attr_or(e, "name", "");
    const std::string what = "<gazebo> <joint> '" + name + "'";
    if (name.empty()) throw InputError(at(e), "<gazebo> <joint> needs a 'name' attribute");
    const std::string type = attr_or(e, "type", "");
    static const std::map<std::string, JointType> types{{"revolute", JointType::Revolute}, {"continuous", JointType::Continuous},
                                                        {"prismatic", JointType::Prismatic}, {"fixed", JointType::Fixed},
                                                        {"ball", JointType::Spherical}, {"universal", JointType::Universal}};
    const auto t = types.find(type);
    if (t == types.end()) {
      diag_.warn(at(e), what + " has type '" + type + "', which loopsim does not read (revolute, continuous, prismatic, fixed, ball, universal): "
                               "not read, the loop it closes stays open");
      return;
    }
    JointSpec j;
    j.is_loop = true;
    j.spelling = "gazebo joint";
    j.where = at(e);
    j.name = name;
    j.type = t->second;
    j.parent = sdf_text(e, "parent", what);
    j.child = sdf_text(e, "child", what);
    for (const std::string* l : {&j.parent, &j.child})
      if (!links_.count(*l)) throw InputError(at(e->FirstChildElement(l == &j.parent ? "parent" : "child")), what + " names unknown link '" + *l + "'");
    if (const XMLElement* p = e->FirstChildElement("pose")) {
      if (const char* rel = p->Attribute("relative_to"); rel && std::string(rel) != j.child)
        throw InputError(at(p), what + " <pose relative_to=\"" + rel + "\">: only poses in the child link's frame are read");
      const auto v = sdf_numbers(p, 6);
      j.X_CJ = {rotation_from_rpy(Vec3(v[3], v[4], v[5])), Vec3(v[0], v[1], v[2])};
    }
    const auto& X_W = zero_pose(spec);
    const Transform X_WJ = X_W.at(j.child) * j.X_CJ;
    j.X_PJ = X_W.at(j.parent).inverse() * X_WJ;
    auto axis = [&](const char* tag, Vec3 fallback) -> std::optional<Vec3> {
      const XMLElement* a = e->FirstChildElement(tag);
      if (!a) return std::nullopt;
      const XMLElement* x = a->FirstChildElement("xyz");
      if (!x) return fallback;
      const auto v = sdf_numbers(x, 3);
      Vec3 out(v[0], v[1], v[2]);
      const char* in = x->Attribute("expressed_in");
      const XMLElement* upm = a->FirstChildElement("use_parent_model_frame");
      const bool model_frame = (in && std::string(in) == "__model__") ||
                               (upm && upm->GetText() && (std::string(upm->GetText()) == "true" || std::string(upm->GetText()) == "1"));
      if (in && !model_frame && std::string(in) != name)
        throw InputError(at(x), what + " <xyz expressed_in=\"" + in + "\">: only the joint frame and __model__ are read");
      if (model_frame) out = X_WJ.R.transpose() * out;  // the model frame is the root link's, the world's at zero
      if (out.norm() < 1e-12) throw InputError(at(x), what + " has a zero <" + tag + ">");
      return out;
    };
    if (auto a = axis("axis", Vec3::UnitZ())) j.axis = *a;
    else if (j.type != JointType::Fixed && j.type != JointType::Spherical) j.axis = Vec3::UnitZ();  // SDF's default axis
    j.axis2 = axis("axis2", Vec3::UnitY());
    if (j.type == JointType::Universal && !j.axis2)
      throw InputError(at(e), "universal " + what + " needs an <axis2> element (its second axis)");
    spec.loops.push_back(std::move(j));
  }

  // A ROS <transmission> that drives several joints from shared actuators (differential, four-bar
  // transmissions) couples them; loopsim does not read it, and says so.
  void warn_coupling_transmission(const XMLElement* e) const {
    std::vector<std::string> joints;
    for (const XMLElement* j = e->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint"))
      if (const char* n = j->Attribute("name"); n && std::find(joints.begin(), joints.end(), n) == joints.end()) joints.push_back(n);
    if (joints.size() < 2) return;
    std::string list;
    for (size_t k = 0; k < joints.size(); ++k) list += (k ? (k + 1 == joints.size() ? "' and '" : "', '") : "'") + joints[k];
    const XMLElement* type = e->FirstChildElement("type");
    const std::string tname = type && type->GetText() ? std::string(" (") + type->GetText() + ")" : "";
    diag_.warn(at(e), "<transmission> '" + attr_or(e, "name", "") + "'" + tname + " couples joints " + list +
                          "': not read, the joints move independently here (write the coupling as <mimic> or <coupling>)");
  }

  std::map<std::string, Transform> zero_pose_;

  void read_extensions(const XMLElement* robot, RobotSpec& spec) {
    for (const XMLElement* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "constraint" && attr_or(e, "type", "") == "rolling") {
        read_rolling(e, spec);
      } else if (tag == "constraint" && (e->FirstChildElement("parent") || e->FirstChildElement("child"))) {
        read_urdfdom_constraint(e, spec);
      } else if (tag == "joint" && is_second_parent(e)) {
        read_second_parent(e, spec);
      } else if (tag == "gazebo") {
        for (const XMLElement* g = e->FirstChildElement("joint"); g; g = g->NextSiblingElement("joint")) read_gazebo_joint(g, spec);
        for (const XMLElement* g = e->FirstChildElement("plugin"); g; g = g->NextSiblingElement("plugin")) {
          // A Gazebo plugin that closes loops at run time (closed_loop_plugin and the like).
          const std::string id = attr_or(g, "name", "") + " " + attr_or(g, "filename", "");
          if (id.find("closed_loop") != std::string::npos || id.find("closedloop") != std::string::npos)
            diag_.warn(at(g), "<gazebo> <plugin> '" + attr_or(g, "name", "") + "' (" + attr_or(g, "filename", "") +
                                  ") closes loops in Gazebo at run time: not read, its loops stay open here (write them as <loop> elements)");
        }
      } else if (tag == "transmission") {
        warn_coupling_transmission(e);
      } else if (tag == "loop" || tag == "constraint") {
        // Canonical <loop>, and the URDF+ draft <constraint type="position"> (point coincidence).
        JointSpec j;
        if (tag == "constraint") {
          const std::string type = attr_or(e, "type", "");
          j.is_loop = true;
          j.spelling = tag;
          j.where = at(e);
          j.name = required(e, "name", "<constraint>");
          if (type != "position")
            throw InputError(at(e), "<constraint> '" + j.name + "' has unknown type '" + type +
                                        "' (with <predecessor>/<successor>: type=\"position\" (a point coincidence) or \"rolling\" "
                                        "(a transmission, with <ratio>); with <parent>/<child>: revolute, prismatic, universal or spherical)");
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
        sd.spring_law = curve(e->FirstChildElement("force_deflection"), "extension");
        sd.damper_law = curve(e->FirstChildElement("force_velocity"), "rate");
        if (!sd.spring_law.empty() && e->Attribute("stiffness"))
          throw InputError(at(e), "spring_damper '" + sd.name + "' has both 'stiffness' and <force_deflection>; give one");
        if (!sd.damper_law.empty() && (e->Attribute("damping") || e->Attribute("damping_degressivity")))
          throw InputError(at(e), "spring_damper '" + sd.name + "' has both 'damping' and <force_velocity>; give one");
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
        read_bump_stop_laws(e, bs);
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
        read_coupling(e, "coupling", "<coupling>", spec);
      } else if (const ModelElementKind* kind = find_model_element_kind(tag)) {
        ModelElementSpec me;
        me.kind = kind;
        me.where = at(e);
        me.name = required(e, "name", "<" + tag + ">");
        me.data = kind->read(XmlSource(*this, e));
        spec.elements.push_back(std::move(me));
      }
    }
  }

  // An element read by its kind (model/model_element.hpp), through the reader's checks.
  class XmlSource final : public ElementSource {
   public:
    XmlSource(const Reader& r, const XMLElement* e) : r_(r), e_(e) {}
    SourceLocation where() const override { return r_.at(e_); }
    std::string tag() const override { return e_->Name(); }
    bool has(std::string_view a) const override { return e_->Attribute(std::string(a).c_str()) != nullptr; }
    std::string text(std::string_view a) const override { return r_.required(e_, std::string(a).c_str(), what()); }
    double number(std::string_view a) const override {
      const std::string name(a);
      r_.required(e_, name.c_str(), what());
      return r_.number(e_, name.c_str(), 0.0);
    }
    double number_or(std::string_view a, double fallback) const override { return r_.number(e_, std::string(a).c_str(), fallback); }
    Vec3 vec3_or(std::string_view a, const Vec3& fallback) const override { return r_.vec3(e_, std::string(a).c_str(), fallback); }
    std::string link(std::string_view a) const override { return r_.link_attr(e_, std::string(a).c_str(), what()); }
    std::unique_ptr<ElementSource> child(std::string_view t) const override {
      const XMLElement* c = e_->FirstChildElement(std::string(t).c_str());
      return c ? std::make_unique<XmlSource>(r_, c) : nullptr;
    }

   private:
    std::string what() const {
      const char* name = e_->Attribute("name");
      return "<" + std::string(e_->Name()) + ">" + (name ? " '" + std::string(name) + "'" : std::string());
    }
    const Reader& r_;
    const XMLElement* e_;
  };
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

RobotSpec load_model_spec(const std::string& path, const UrdfOptions& options, Diagnostics& diagnostics) {
  RobotSpec spec = parse_urdf_file(path, options, diagnostics);
  warn_unread_sidecars(path, options.loops_file, diagnostics);
  if (!options.loops_file.empty()) apply_loops_sidecar(options.loops_file, spec, diagnostics);
  if (options.base == BaseMode::Floating) make_base_floating(spec, diagnostics);
  std::vector<AppliedOverride> applied = apply_model_overrides(options.overrides, spec);
  if (options.applied) *options.applied = std::move(applied);
  return spec;
}

Model load_model(const std::string& path, const UrdfOptions& options, Diagnostics& diagnostics) {
  const RobotSpec spec = load_model_spec(path, options, diagnostics);
  Model model = build_model(spec, diagnostics);
  if (options.strict && !diagnostics.warnings.empty()) {
    // The first warning becomes the error; the others stay warnings, printed before it.
    const Diagnostic w = diagnostics.warnings.front();
    diagnostics.warnings.erase(diagnostics.warnings.begin());
    throw InputError(w.where, w.message + " (an error with --strict)");
  }
  return model;
}

}  // namespace loopsim
