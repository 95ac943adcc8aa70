// Model overrides applied to a RobotSpec (model_overrides.hpp).
#include "model/model_overrides.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

namespace loopsim {

namespace {

using Names = std::vector<std::string>;

const std::map<std::string, Names>& attributes() {
  static const std::map<std::string, Names> a = {
      {"link", {"mass", "ixx", "iyy", "izz", "ixy", "ixz", "iyz", "com"}},
      {"joint", {"xyz", "damping", "friction", "lower", "upper"}},
      {"loop", {"xyz", "successor_xyz", "length"}},
      {"spring_damper", {"stiffness", "damping", "damping_degressivity", "free_length", "predecessor_xyz", "successor_xyz"}},
      {"bump_stop", {"stiffness", "min_length", "max_length", "predecessor_xyz", "successor_xyz"}},
      {"antiroll_bar", {"stiffness", "left_xyz", "right_xyz"}},
      {"tire", {"radius", "width", "center"}},
  };
  return a;
}

std::string list(const Names& names) {
  std::string s;
  for (size_t i = 0; i < names.size() && i < 12; ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > 12) s += ", ... (" + std::to_string(names.size()) + " in all)";
  return names.empty() ? "none" : s;
}

bool matches(const std::string& pattern, const std::string& name) { return ::fnmatch(pattern.c_str(), name.c_str(), 0) == 0; }

// A number slot of a spec: read it (for the record) and write it.
struct Slot {
  std::function<std::vector<double>()> get;
  std::function<void(const std::vector<double>&)> set;
};

Slot scalar(double& x) {
  return {[&x] { return std::vector<double>{x}; }, [&x](const std::vector<double>& v) { x = v[0]; }};
}
Slot vec3(Vec3& p) {
  return {[&p] { return std::vector<double>{p.x(), p.y(), p.z()}; }, [&p](const std::vector<double>& v) { p = Vec3(v[0], v[1], v[2]); }};
}

[[noreturn]] void fail(const ModelOverride& o, const std::string& message) {
  throw InputError(o.where, "model_overrides." + o.key + ": " + message);
}

// Values that must not be negative: masses, stiffnesses, damping, lengths, radii.
bool non_negative(const std::string& element, const std::string& attribute) {
  if (attribute == "mass" || attribute == "stiffness" || attribute == "damping" || attribute == "damping_degressivity" ||
      attribute == "friction" || attribute == "free_length" || attribute == "length" || attribute == "min_length" ||
      attribute == "max_length" || attribute == "radius" || attribute == "width")
    return true;
  return element == "link" && (attribute == "ixx" || attribute == "iyy" || attribute == "izz");
}

// The slot of `o.attribute` in one element, or nullopt-like empty Slot with a message.
Slot link_slot(const ModelOverride& o, LinkSpec& l) {
  if (!l.inertial) fail(o, "link '" + l.name + "' has no <inertial> to change (a massless link)");
  InertialSpec& in = *l.inertial;
  const std::string& a = o.attribute;
  if (a == "mass") return scalar(in.mass);
  if (a == "com") return vec3(in.X_LI.p);
  const int i = a[1] - 'x', j = a[2] - 'x';  // ixx .. iyz
  return {[&in, i, j] { return std::vector<double>{in.inertia(i, j)}; },
          [&in, i, j](const std::vector<double>& v) { in.inertia(i, j) = in.inertia(j, i) = v[0]; }};
}

Slot joint_slot(const ModelOverride& o, JointSpec& j) {
  const std::string& a = o.attribute;
  if (a == "xyz") return vec3(j.X_PJ.p);
  if (a == "successor_xyz") return vec3(j.X_CJ.p);
  if (a == "length") return scalar(j.length);
  if (a == "damping") return scalar(j.damping);
  if (a == "friction") return scalar(j.friction);
  if (!j.limits) fail(o, "joint '" + j.name + "' has no <limit> to change");
  return scalar(a == "lower" ? j.limits->lower : j.limits->upper);
}

Slot tire_slot(const ModelOverride& o, TireSpec& t) {
  const std::string& a = o.attribute;
  if (a == "radius") return scalar(t.radius);
  if (a == "width") return scalar(t.width);
  if (a == "center") return vec3(t.center);
  const auto dot = a.find('.');
  const std::string group = a.substr(0, dot), attr = a.substr(dot + 1);
  const auto g = t.groups.find(group);
  Names have;
  if (g == t.groups.end()) {
    for (const auto& [k, v] : t.groups) have.push_back(k);
    fail(o, "tire '" + t.name + "' has no <" + group + "> (it has: " + list(have) + "; radius, width, center)");
  }
  const auto v = g->second.find(attr);
  if (v == g->second.end()) {
    for (const auto& [k, x] : g->second) have.push_back(k);
    fail(o, "tire '" + t.name + "' <" + group + "> has no attribute '" + attr + "' (it has: " + list(have) + ")");
  }
  return scalar(v->second);
}

// Every element of a kind whose name matches, each with its slot.
template <typename Element, typename SlotOf>
void apply_to(const ModelOverride& o, std::vector<Element>& elements, const std::string& what, SlotOf slot_of, AppliedOverride& rec) {
  Names all;
  for (Element& e : elements) {
    all.push_back(e.name);
    if (!matches(o.name, e.name)) continue;
    Slot s = slot_of(o, e);
    rec.names.push_back(e.name);
    rec.previous.push_back(s.get());
    s.set(o.values);
  }
  if (rec.names.empty()) fail(o, "the model has no " + what + " '" + o.name + "' (it has: " + list(all) + ")");
}

// The kind of the spec's elements read by their kinds whose tag is `tag` (null: none).
const ModelElementKind* element_kind(const RobotSpec& spec, const std::string& tag) {
  for (const ModelElementSpec& e : spec.elements)
    if (e.kind->tag() == tag) return e.kind;
  return nullptr;
}

}  // namespace

const std::vector<std::string>& model_override_elements() {
  static const Names e = {"link", "joint", "loop", "spring_damper", "bump_stop", "antiroll_bar", "tire"};
  return e;
}

const std::vector<std::string>& model_override_attributes(const std::string& element) {
  static const Names none;
  const auto it = attributes().find(element);
  return it == attributes().end() ? none : it->second;
}

int model_override_arity(const std::string& /*element*/, const std::string& attribute) {
  return attribute == "xyz" || attribute == "com" || attribute == "center" ||
                 (attribute.size() > 4 && attribute.compare(attribute.size() - 4, 4, "_xyz") == 0)
             ? 3
             : 1;
}

std::vector<AppliedOverride> apply_model_overrides(const std::vector<ModelOverride>& overrides, RobotSpec& spec) {
  std::vector<AppliedOverride> out;
  for (const ModelOverride& o : overrides) {
    for (const double v : o.values)
      if (!std::isfinite(v)) fail(o, "the value must be finite");
    if (non_negative(o.element, o.attribute) && o.values[0] < 0) fail(o, o.attribute + " must not be negative");
    AppliedOverride rec{o.key, o.text, o.where, {}, {}};
    const std::string& el = o.element;
    if (el == "link") {
      apply_to(o, spec.links, "link", link_slot, rec);
    } else if (el == "joint") {
      apply_to(o, spec.joints, "joint", joint_slot, rec);
    } else if (el == "loop") {
      apply_to(o, spec.loops, "loop closure", joint_slot, rec);
    } else if (el == "spring_damper") {
      apply_to(o, spec.spring_dampers, "spring_damper", [](const ModelOverride& o, SpringDamperSpec& s) {
        const std::string& a = o.attribute;
        if (a == "stiffness") return scalar(s.stiffness);
        if (a == "damping") return scalar(s.damping);
        if (a == "damping_degressivity") return scalar(s.degressivity);
        if (a == "free_length") return scalar(s.free_length);
        return a == "predecessor_xyz" ? vec3(s.p_P) : vec3(s.p_S);
      }, rec);
    } else if (el == "bump_stop") {
      apply_to(o, spec.bump_stops, "bump_stop", [](const ModelOverride& o, BumpStopSpec& s) {
        const std::string& a = o.attribute;
        if (a == "stiffness") return scalar(s.stiffness);
        if (a == "min_length") return scalar(s.min_length);
        if (a == "max_length") return scalar(s.max_length);
        return a == "predecessor_xyz" ? vec3(s.p_P) : vec3(s.p_S);
      }, rec);
    } else if (el == "antiroll_bar") {
      apply_to(o, spec.antiroll_bars, "antiroll_bar", [](const ModelOverride& o, AntiRollBarSpec& s) {
        const std::string& a = o.attribute;
        if (a == "stiffness") return scalar(s.stiffness);
        return a == "left_xyz" ? vec3(s.p_L) : vec3(s.p_R);
      }, rec);
    } else if (el == "tire") {
      apply_to(o, spec.tires, "tire", tire_slot, rec);
    } else if (const ModelElementKind* kind = element_kind(spec, el)) {
      // An element read by its kind (model_element.hpp): the kind says where the number is.
      const auto numbers = kind->numbers();
      const auto n = std::find_if(numbers.begin(), numbers.end(), [&](const ElementNumber& x) { return x.attribute == o.attribute; });
      Names have;
      for (const ElementNumber& x : numbers) have.push_back(x.attribute);
      if (n == numbers.end()) fail(o, el + " has no number '" + o.attribute + "' to set (it has: " + list(have) + ")");
      if (static_cast<int>(o.values.size()) != n->count)
        fail(o, el + "." + o.attribute + " takes " + std::to_string(n->count) + (n->count == 1 ? " number" : " numbers"));
      if (n->non_negative && o.values[0] < 0) fail(o, o.attribute + " must not be negative");
      Names all;
      for (ModelElementSpec& e : spec.elements) {
        if (e.kind != kind) continue;
        all.push_back(e.name);
        if (!matches(o.name, e.name)) continue;
        double* x = kind->number_in(e.data, o.attribute);
        if (!x) fail(o, el + " '" + e.name + "' has no number '" + o.attribute + "'");
        rec.names.push_back(e.name);
        rec.previous.emplace_back(x, x + n->count);
        std::copy(o.values.begin(), o.values.end(), x);
      }
      if (rec.names.empty()) fail(o, "the model has no " + el + " '" + o.name + "' (it has: " + list(all) + ")");
    } else {
      fail(o, "unknown element kind '" + el + "' (known: " + list(model_override_elements()) + ")");
    }
    out.push_back(std::move(rec));
  }
  return out;
}

}  // namespace loopsim
