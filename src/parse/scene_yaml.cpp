// Scene files (YAML) into a Scene. The one translation unit that sees yaml-cpp.
//
// Reading happens in three steps: load the document (syntax errors, several documents, a root that
// is not a map), apply the --set overrides to the tree, then convert the tree key by key, checking
// every key and value on the way. Errors name the key path (`solver.tolerance`, `loads[1].table`)
// and carry the line of the offending key or value; errors in overridden values are reported at
// "--set" instead, since the file's lines say nothing about them.
#include "parse/scene_yaml.hpp"

#include "common/text.hpp"
#include "dynamics/force_element.hpp"
#include "io/files.hpp"
#include "parse/yaml_document.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace loopsim {

namespace {

namespace fs = std::filesystem;
using Keys = std::vector<std::string>;

// The keys of each map with fixed keys, in documentation order (listed by "unknown key" errors).
const Keys kSceneKeys = {"model",    "loops", "base", "duration",      "gravity", "initial", "effects",     "loads",  "vehicle",
                         "tires",    "steering",      "drivers",       "speed_control", "aero", "equilibrium", "reference", "solver",
                         "outputs", "render", "limits", "model_overrides"};
const Keys kLimitKeys = {"max_steps", "max_rows", "max_frames"};
const Keys kInitialKeys = {"joints", "hold", "velocity"};
const Keys kVehicleKeys = {"chassis"};
const Keys kTireKeys = {"model", "road_height", "relaxation", "brake_torque_n_m", "brake_front_share"};
const Keys kSteeringKeys = {"driver", "ratio", "linkage_gain_deg_per_mm", "handwheel_deg"};
const Keys kDriverKeys = {"table", "ramp", "sine"};
const Keys kRampKeys = {"t0", "t1", "from", "to"};
const Keys kSineKeys = {"amplitude", "frequency_hz", "phase_deg", "offset"};
const Keys kSpeedControlKeys = {"speed_km_h", "speed_m_s", "kp", "ki", "driven"};
const Keys kAeroKeys = {"cd_area", "density"};
const Keys kEquilibriumKeys = {"enabled", "tolerance", "max_iterations"};
const Keys kTireModels = {"linear", "bilinear", "fiala", "pacejka", "ua"};
const Keys kReferenceKeys = {"output", "columns", "values", "file", "source"};
const Keys kReferenceOutputs = {"bodies", "joints", "points", "channels"};
const Keys kJointInitialKeys = {"position", "velocity"};
const Keys kLoadKeys = {"joint", "effort", "table"};
const Keys kSolverKeys = {"method",
                          "integrator",
                          "linear",
                          "tolerance",
                          "step",
                          "max_step",
                          "projection_tolerance",
                          "max_projection_iterations",
                          "projection_stall_factor",
                          "baumgarte_alpha",
                          "baumgarte_beta"};
const Keys kOutputKeys = {"every", "bodies", "joints", "points", "channels", "reactions"};
const Keys kPointKeys = {"link", "xyz"};

// The names the solver settings may take.

const SourceLocation kOverrideLocation{"--set", 0};

bool contains(const Keys& keys, const std::string& key) {
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

std::string join(const Keys& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

std::string child_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

// User text in a message, quoted and kept on one line (control characters escaped, long text cut).
std::string quote(const std::string& text) {
  constexpr size_t kMaxShown = 60;
  std::string out;
  for (const char c : text.substr(0, kMaxShown)) {
    if (c == '\n')
      out += "\\n";
    else if (c == '\t')
      out += "\\t";
    else if (static_cast<unsigned char>(c) < 0x20)
      out += '?';
    else
      out += c;
  }
  return "'" + out + (text.size() > kMaxShown ? "...'" : "'");
}

// What a node is, for "must be X, not Y" messages.
std::string describe(const YAML::Node& node) {
  if (node.IsScalar()) return quote(node.Scalar());
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a map";
  return "empty";
}

// 1-based line of a node; 0 when it has no position (an empty document).
int line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.is_null() ? 0 : mark.line + 1;
}

// The YAML text of a value: a scalar as written (unquoted), a list in flow style, empty as "".
std::string yaml_text(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  if (!node.IsSequence()) return "";
  YAML::Node flow = YAML::Clone(node);
  flow.SetStyle(YAML::EmitterStyle::Flow);
  YAML::Emitter out;
  out << flow;
  return out.c_str();
}

// ---------------------------------------------------------------------------------------------
// Loading and overrides

// The one document of the file, which must be a map.
YAML::Node load_document(const std::string& yaml, const std::string& file) {
  YamlDocument doc = read_yaml_document(yaml);
  if (!doc.problem.empty()) throw InputError({file, doc.line}, doc.problem);
  if (doc.root.IsNull())
    throw InputError({file, doc.root.IsDefined() ? line_of(doc.root) : 0}, "the scene is empty; it needs at least a 'model' key");
  const YAML::Node& root = doc.root;
  if (!root.IsMap())
    throw InputError({file, line_of(root)},
                     "the scene must be a map of keys (" + join(kSceneKeys) + "), not " + describe(root));
  return root;
}

// What the scene allows at a key path, for --set: a map with fixed keys (`keys`), a map of any
// keys (`keys` null: joint and point names chosen by the scene, the renderer's settings), or a
// value (`is_map` false). `path` is a prefix whose keys were checked level by level.
struct Level {
  bool is_map = false;
  const Keys* keys = nullptr;
};

Level level_at(const Keys& path) {
  const size_t n = path.size();
  if (n == 0) return {true, &kSceneKeys};
  const std::string& top = path[0];
  if (top == "render" || top == "model_overrides") return {true, nullptr};  // names chosen by the scene / the model
  if (top == "solver" && n == 1) return {true, &kSolverKeys};
  if (n == 1) {
    if (top == "vehicle") return {true, &kVehicleKeys};
    if (top == "tires") return {true, &kTireKeys};
    if (top == "steering") return {true, &kSteeringKeys};
    if (top == "speed_control") return {true, &kSpeedControlKeys};
    if (top == "aero") return {true, &kAeroKeys};
    if (top == "equilibrium") return {true, &kEquilibriumKeys};
    if (top == "reference") return {true, &kReferenceKeys};
    if (top == "limits") return {true, &kLimitKeys};
  }
  if (top == "drivers") {
    if (n == 1) return {true, nullptr};
    if (n == 2) return {true, &kDriverKeys};
    if (n == 3 && path[2] == "ramp") return {true, &kRampKeys};
    if (n == 3 && path[2] == "sine") return {true, &kSineKeys};
  }
  if (top == "initial") {
    if (n == 1) return {true, &kInitialKeys};
    if (path[1] == "joints" && n == 2) return {true, nullptr};
    if (path[1] == "joints" && n == 3) return {true, &kJointInitialKeys};
  }
  if (top == "outputs") {
    if (n == 1) return {true, &kOutputKeys};
    if (path[1] == "points" && n == 2) return {true, nullptr};
    if (path[1] == "points" && n == 3) return {true, &kPointKeys};
  }
  return {};
}

// Applies one "dotted.key=value" to the tree. Known maps on the way that the file lacks are
// created. Every path written or created is added to `written`.
void apply_override(YAML::Node root, const std::string& text, std::set<std::string>& written) {
  const auto equals = text.find('=');
  if (equals == std::string::npos) throw InputError(kOverrideLocation, quote(text) + " is not of the form KEY=VALUE");
  const std::string key = text.substr(0, equals);
  const YamlDocument doc = read_yaml_document(text.substr(equals + 1));
  if (!doc.problem.empty()) throw InputError(kOverrideLocation, "the value of " + quote(key) + ": " + doc.problem);
  YAML::Node value = doc.root;

  Keys segments;
  std::stringstream split(key);
  for (std::string segment; std::getline(split, segment, '.');) segments.push_back(segment);
  if (segments.empty() || key.back() == '.') segments.push_back("");  // "" or "a.": an empty last key

  YAML::Node node = root;
  std::string path;
  for (size_t i = 0; i < segments.size(); ++i) {
    const std::string parent = path;
    const Level level = level_at(Keys(segments.begin(), segments.begin() + i));
    path = child_path(path, segments[i]);
    if (!level.is_map)
      throw InputError(kOverrideLocation, "unknown key " + quote(path) + " (" + quote(parent) + " has no keys)");
    if (segments[i].empty() || (level.keys && !contains(*level.keys, segments[i])))
      throw InputError(kOverrideLocation,
                       "unknown key " + quote(path) + (level.keys ? " (known: " + join(*level.keys) + ")" : ""));
    YAML::Node child = node[segments[i]];  // added to `node` when assigned
    if (i + 1 == segments.size()) {
      child = value;
      written.insert(path);
      return;
    }
    if (!child.IsDefined() || child.IsNull()) {
      child = YAML::Node(YAML::NodeType::Map);
      written.insert(path);
    } else if (!child.IsMap()) {
      throw InputError(kOverrideLocation, "cannot set " + quote(key) + ": " + quote(path) + " is not a map");
    }
    node.reset(child);  // descend (assignment would overwrite `node`'s content instead)
  }
}

// A scene's tree as its reader sees it, with every alias expanded, is bounded: a "billion laughs"
// document (each level an alias list of the one below) is a few lines and expands without end.
// The count stops at the bound, so the check costs at most kMaxNodes visits.
constexpr long kMaxNodes = 1'000'000;

void check_expanded_size(const YAML::Node& root, const std::string& file) {
  long visited = 0;
  std::vector<YAML::Node> stack{root};
  while (!stack.empty()) {
    const YAML::Node node = stack.back();
    stack.pop_back();
    if (++visited > kMaxNodes)
      throw InputError({file, line_of(node)}, "the scene expands to more than " + std::to_string(kMaxNodes) +
                                                  " YAML nodes (aliases of aliases?); a scene is far smaller");
    if (node.IsSequence())
      for (size_t i = 0; i < node.size(); ++i) stack.push_back(node[i]);
    else if (node.IsMap())
      for (auto it = node.begin(); it != node.end(); ++it) {
        stack.push_back(it->first);
        stack.push_back(it->second);
      }
  }
}

// ---------------------------------------------------------------------------------------------
// Conversion

// A node on its way into the Scene, with its key path for messages and where it came from: a
// line of the file, or --set.
struct Field {
  YAML::Node node;
  std::string path;
  int line = 0;
  bool from_override = false;
};

// One key of a map: the key (its line is the key's) and its value (the value's line, or the
// key's when the value is empty, whose mark yaml-cpp puts at the next token). The key comes from
// --set when its map does or when --set added it; the value when its map does or --set wrote it.
struct Entry {
  Field key;
  Field value;
  std::string name() const { return key.node.Scalar(); }
};

// A map's entries in file order, each key checked (a name, known, once).
struct Map {
  std::vector<Entry> entries;
  const Entry* find(const std::string& name) const {
    for (const Entry& e : entries)
      if (e.name() == name) return &e;
    return nullptr;
  }
};

enum class Bound { none, positive, non_negative };

class Reader {
 public:
  Reader(std::string file, std::set<std::string> overridden)
      : file_(std::move(file)), overridden_(std::move(overridden)) {}

  Scene scene(const YAML::Node& root, const std::string& base_dir) const {
    Scene s;
    s.file = file_;
    s.name = fs::path(file_).stem().string();
    // Sections the file omits are located at the file itself.
    const SourceLocation none{file_, 0};
    s.model_where = s.hold_where = s.effects_where = s.solver.where = s.outputs.where = s.render.where = none;
    s.initial_velocity_where = s.vehicle.where = s.tires.where = s.equilibrium.where = s.limits.where = none;

    const Field top{root, "", line_of(root), false};
    const Map m = map(top, &kSceneKeys, "a map of keys");
    const Entry* model = m.find("model");
    if (!model) fail(top, "missing key 'model' (the URDF file to simulate)");
    for (const Entry& e : m.entries) {
      const std::string& key = e.name();
      if (key == "model") {
        const fs::path path = text(e.value, "a file path");
        s.model = (path.is_absolute() ? path : fs::path(base_dir) / path).string();
        s.model_where = where(e);
      } else if (key == "loops") {
        const fs::path path = text(e.value, "a file path (an Extended URDF loop sidecar)");
        s.loops = (path.is_absolute() ? path : fs::path(base_dir) / path).string();
      } else if (key == "base") {
        s.floating_base = choice(e.value, "base", {"fixed", "floating"}) == "floating";
      } else if (key == "duration") {
        s.duration = number(e.value, Bound::positive);
      } else if (key == "gravity") {
        s.gravity = vec3(e.value);
      } else if (key == "initial") {
        read_initial(e.value, s);
      } else if (key == "effects") {
        s.effects = effects(e.value);
        s.effects_where = where(e);
      } else if (key == "loads") {
        for (const Field& item : list(e.value, "a list of loads")) s.loads.push_back(load(item));
      } else if (key == "vehicle") {
        for (const Entry& v : map(e.value, &kVehicleKeys, "a map with 'chassis'").entries)
          s.vehicle.chassis = text(v.value, "a link name");
        s.vehicle.where = where(e);
      } else if (key == "tires") {
        for (const Entry& v : map(e.value, &kTireKeys, "a map of tyre settings").entries) {
          if (v.name() == "model") s.tires.model = choice(v.value, "tyre model", kTireModels);
          if (v.name() == "road_height") s.tires.road_height = number(v.value);
          if (v.name() == "relaxation") s.tires.relaxation = boolean(v.value);
          if (v.name() == "brake_torque_n_m") {
            s.tires.brake_torque = load_table(v.value);
            for (const auto& row : s.tires.brake_torque)
              if (!(row.second >= 0.0)) fail(v.value, quote(v.value.path) + " needs brake torques >= 0 (N m; the brake opposes the spin)");
          }
          if (v.name() == "brake_front_share") {
            s.tires.brake_front_share = number(v.value);
            if (!(s.tires.brake_front_share >= 0.0 && s.tires.brake_front_share <= 1.0))
              fail(v.value, quote(v.value.path) + " must be in [0, 1]");
          }
        }
        s.tires.where = where(e);
      } else if (key == "steering") {
        s.steering = steering(e.value);
        s.steering->where = where(e);
      } else if (key == "drivers") {
        for (const Entry& d : map(e.value, nullptr, "a map from <driver> names to their motion").entries) {
          s.drivers[d.name()] = driver(d.value);
          s.drivers[d.name()].where = where(d);
        }
      } else if (key == "speed_control") {
        s.speed_control = speed_control(e.value);
        s.speed_control->where = where(e);
      } else if (key == "aero") {
        AeroSettings a;
        for (const Entry& v : map(e.value, &kAeroKeys, "a map with 'cd_area' and 'density'").entries) {
          if (v.name() == "cd_area") a.cd_area = number(v.value, Bound::non_negative);
          if (v.name() == "density") a.density = number(v.value, Bound::positive);
        }
        a.where = where(e);
        s.aero = a;
      } else if (key == "equilibrium") {
        for (const Entry& v : map(e.value, &kEquilibriumKeys, "a map of equilibrium settings").entries) {
          if (v.name() == "enabled") s.equilibrium.enabled = boolean(v.value);
          if (v.name() == "tolerance") s.equilibrium.tolerance = number(v.value, Bound::positive);
          if (v.name() == "max_iterations") s.equilibrium.max_iterations = positive_integer(v.value);
        }
        s.equilibrium.where = where(e);
      } else if (key == "reference") {
        s.reference = reference(e.value, base_dir);
        s.reference->where = where(e);
      } else if (key == "solver") {
        s.solver = solver(e.value, where(e));
        s.solver.where = where(e);
      } else if (key == "outputs") {
        s.outputs = outputs(e.value, where(e));
        s.outputs.where = where(e);
      } else if (key == "limits") {
        for (const Entry& v : map(e.value, &kLimitKeys, "a map of limits").entries) {
          double& limit = v.name() == "max_steps" ? s.limits.max_steps : v.name() == "max_rows" ? s.limits.max_rows : s.limits.max_frames;
          limit = number(v.value, Bound::positive);
        }
        s.limits.where = where(e);
      } else if (key == "render") {
        s.render = render(e.value);
        s.render.where = where(e);
      } else if (key == "model_overrides") {
        model_overrides(e.value, {}, s.model_overrides);
      }
    }
    check_limits(s);
    return s;
  }

  // What the settings imply, against `limits` (frames are checked by the renderer's caller, which
  // reads render.fps).
  static void check_limits(const Scene& s) {
    auto text = [](double x) {
      std::ostringstream o;
      o.precision(3);
      o << x;
      return o.str();
    };
    const bool fixed = is_fixed_step(s.solver.integrator);
    if (fixed || s.solver.max_step > 0) {
      const double h = fixed ? (s.solver.max_step > 0 ? std::min(s.solver.step, s.solver.max_step) : s.solver.step) : s.solver.max_step;
      const double steps = s.duration / h;
      if (!(steps <= s.limits.max_steps))
        throw InputError(fixed && !(s.solver.max_step > 0 && s.solver.max_step < s.solver.step) ? s.solver.step_where : s.solver.max_step_where,
                         std::string(fixed ? "solver.step" : "solver.max_step") + " = " + text(h) + " s over duration " + text(s.duration) +
                             " s implies " + text(steps) + " steps, above limits.max_steps = " + text(s.limits.max_steps) +
                             " (raise it, e.g. --set limits.max_steps=" + text(std::ceil(steps)) + ", if the run really needs them)");
    }
    const double rows = s.duration / s.outputs.every + 1;
    if (!(rows <= s.limits.max_rows))
      throw InputError(s.outputs.every_where, "outputs.every = " + text(s.outputs.every) + " s over duration " + text(s.duration) +
                                                  " s implies " + text(rows) + " rows per CSV, above limits.max_rows = " + text(s.limits.max_rows) +
                                                  " (raise it, e.g. --set limits.max_rows=" + text(std::ceil(rows)) + ", if the run really needs them)");
  }

 private:
  std::string file_;
  std::set<std::string> overridden_;  // key paths written by --set

  SourceLocation at(const Field& f) const {
    return f.from_override ? kOverrideLocation : SourceLocation{file_, f.line};
  }

  // The location of a setting, for the Scene's `where` fields: its key's line, or --set when
  // --set wrote its value.
  SourceLocation where(const Entry& e) const {
    return e.value.from_override ? kOverrideLocation : SourceLocation{file_, e.key.line};
  }

  [[noreturn]] void fail(const Field& f, const std::string& message) const { throw InputError(at(f), message); }

  [[noreturn]] void fail_type(const Field& f, const std::string& expected) const {
    fail(f, quote(f.path) + " must be " + expected + ", not " + describe(f.node));
  }

  // --- shapes -------------------------------------------------------------------------------

  // `known`: the allowed keys, or null for a map of names (joints, points, render settings).
  Map map(const Field& f, const Keys* known, const std::string& expected) const {
    if (!f.node.IsMap()) fail_type(f, expected);
    Map m;
    for (auto it = f.node.begin(); it != f.node.end(); ++it) {
      const int key_line = line_of(it->first);  // 0: a key that --set added
      const bool key_from_override = f.from_override || key_line == 0;
      if (!it->first.IsScalar())
        fail({it->first, f.path, key_line, key_from_override},
             "keys" + (f.path.empty() ? "" : " in " + quote(f.path)) + " must be names, not " + describe(it->first));
      const std::string path = child_path(f.path, it->first.Scalar());
      const Entry e{{it->first, path, key_line, key_from_override},
                    {it->second, path, it->second.IsNull() ? key_line : line_of(it->second),
                     f.from_override || overridden_.count(path) > 0}};
      if (!known) valid_text(e.key, e.name());  // a name chosen by the scene (joint, point)
      if (known && !contains(*known, e.name()))
        fail(e.key, "unknown key " + quote(e.key.path) + " (known: " + join(*known) + ")");
      if (const Entry* first = m.find(e.name()))
        fail(e.key, "duplicate key " + quote(e.key.path) + " (first at line " + std::to_string(first->key.line) + ")");
      m.entries.push_back(e);
    }
    return m;
  }

  std::vector<Field> list(const Field& f, const std::string& expected) const {
    if (!f.node.IsSequence()) fail_type(f, expected);
    return items(f);
  }

  // The items of a sequence.
  static std::vector<Field> items(const Field& f) {
    std::vector<Field> out;
    for (size_t i = 0; i < f.node.size(); ++i)
      out.push_back({f.node[i], f.path + "[" + std::to_string(i) + "]", line_of(f.node[i]), f.from_override});
    return out;
  }

  // --- values -------------------------------------------------------------------------------

  double number(const Field& f, Bound bound = Bound::none) const {
    double v = 0.0;
    const bool ok = f.node.IsScalar() && YAML::convert<double>::decode(f.node, v) && std::isfinite(v) &&
                    (bound == Bound::none || v > 0.0 || (bound == Bound::non_negative && v == 0.0));
    if (!ok)
      fail_type(f, bound == Bound::positive       ? "a positive number"
                   : bound == Bound::non_negative ? "a non-negative number"
                                                  : "a number");
    return v;
  }

  int positive_integer(const Field& f) const {
    int v = 0;
    if (!f.node.IsScalar() || !YAML::convert<int>::decode(f.node, v) || v <= 0) fail_type(f, "a positive integer");
    return v;
  }

  bool boolean(const Field& f) const {
    bool v = false;
    if (!f.node.IsScalar() || !YAML::convert<bool>::decode(f.node, v)) fail_type(f, "true or false");
    return v;
  }

  std::string text(const Field& f, const std::string& expected) const {
    if (!f.node.IsScalar() || f.node.Scalar().empty()) fail_type(f, expected);
    valid_text(f, f.node.Scalar());
    return f.node.Scalar();
  }

  // Names and paths end up in CSV headers, messages and open(): UTF-8 without control characters.
  void valid_text(const Field& f, const std::string& value) const {
    const std::string problem = text_problem(value);
    if (!problem.empty()) fail(f, quote(f.path) + " " + problem + "; names and paths must be UTF-8 text without control characters");
  }

  // One of `options`; `what` names the kind of value ("method") in the message.
  std::string choice(const Field& f, const std::string& what, const Keys& options) const {
    const std::string v = text(f, "a name");
    if (!contains(options, v))
      fail(f, "unknown " + what + " " + quote(v) + " in " + quote(f.path) + " (known: " + join(options) + ")");
    return v;
  }

  Vec3 vec3(const Field& f) const {
    if (!f.node.IsSequence() || f.node.size() != 3) fail_type(f, "a list of 3 numbers");
    const std::vector<Field> xyz = items(f);
    return {number(xyz[0]), number(xyz[1]), number(xyz[2])};
  }

  std::vector<std::string> names(const Field& f) const {
    std::vector<std::string> out;
    for (const Field& item : list(f, "a list of names")) out.push_back(text(item, "a name"));
    return out;
  }

  // "all", or a list of names.
  void selection(const Field& f, bool& all, std::vector<std::string>& list) const {
    if (f.node.IsScalar() && f.node.Scalar() == "all")
      all = true;
    else if (f.node.IsSequence())
      list = names(f);
    else
      fail_type(f, "'all' or a list of names");
  }

  // --- sections -----------------------------------------------------------------------------

  void read_initial(const Field& f, Scene& s) const {
    for (const Entry& e : map(f, &kInitialKeys, "a map with 'joints' and 'hold'").entries) {
      if (e.name() == "hold") {
        s.hold = names(e.value);
        s.hold_where = where(e);
        continue;
      }
      if (e.name() == "velocity") {
        s.initial_velocity = vec3(e.value);
        s.initial_velocity_where = where(e);
        continue;
      }
      for (const Entry& joint : map(e.value, nullptr, "a map of joint names").entries) {
        const Map values = map(joint.value, &kJointInitialKeys, "a map with 'position' and/or 'velocity'");
        JointInitial ji;
        ji.where = where(joint);
        if (const Entry* p = values.find("position")) ji.position = number(p->value);
        if (const Entry* v = values.find("velocity")) ji.velocity = number(v->value);
        if (!ji.position && !ji.velocity)
          fail(joint.key, quote(joint.key.path) + " needs 'position' and/or 'velocity'");
        s.initial[joint.name()] = ji;
      }
    }
  }

  std::vector<std::string> effects(const Field& f) const {
    std::vector<std::string> out;
    for (const Field& item : list(f, "a list of effect names")) {
      const std::string name = choice(item, "effect", known_effects());
      if (contains(out, name)) fail(item, "effect " + quote(name) + " is listed twice in " + quote(f.path));
      out.push_back(name);
    }
    return out;
  }

  LoadSpec load(const Field& f) const {
    const Map m = map(f, &kLoadKeys, "a map with 'joint' and 'effort' or 'table'");
    LoadSpec l;
    l.where = at(f);
    const Entry* joint = m.find("joint");
    const Entry* effort = m.find("effort");
    const Entry* table = m.find("table");
    if (!joint) fail(f, quote(f.path) + " needs a 'joint'");
    if (effort && table) fail(f, quote(f.path) + " has both 'effort' and 'table'; give one");
    if (!effort && !table) fail(f, quote(f.path) + " needs an 'effort' or a 'table'");
    l.joint = text(joint->value, "a joint name");
    if (effort) l.effort = number(effort->value);
    if (table) l.table = load_table(table->value);
    return l;
  }

  std::vector<std::pair<double, double>> load_table(const Field& f) const {
    const std::vector<Field> rows = list(f, "a list of rows [t, effort]");
    if (rows.empty()) fail(f, quote(f.path) + " needs at least one row [t, effort]");
    std::vector<std::pair<double, double>> table;
    std::string previous_t;  // as written, for the message
    for (const Field& row : rows) {
      if (!row.node.IsSequence() || row.node.size() != 2) fail_type(row, "a row [t, effort]");
      const std::vector<Field> cells = items(row);
      const double t = number(cells[0]);
      if (!table.empty() && t <= table.back().first)
        fail(cells[0], quote(row.path) + " has t = " + cells[0].node.Scalar() + " after t = " + previous_t +
                           "; times must increase strictly");
      table.emplace_back(t, number(cells[1]));
      previous_t = cells[0].node.Scalar();
    }
    return table;
  }

  SteeringSettings steering(const Field& f) const {
    SteeringSettings st;
    const Map m = map(f, &kSteeringKeys, "a map of steering settings");
    for (const char* required : {"driver", "linkage_gain_deg_per_mm", "handwheel_deg"})
      if (!m.find(required)) fail(f, quote(f.path) + " needs '" + required + "'");
    for (const Entry& e : m.entries) {
      const std::string& key = e.name();
      if (key == "driver") st.driver = text(e.value, "a driver name");
      if (key == "ratio") st.ratio = number(e.value, Bound::positive);
      if (key == "linkage_gain_deg_per_mm") {
        st.linkage_gain_deg_per_mm = number(e.value);
        if (st.linkage_gain_deg_per_mm == 0.0) fail(e.value, quote(e.value.path) + " must not be zero");
      }
      if (key == "handwheel_deg") st.handwheel_deg = load_table(e.value);
    }
    return st;
  }

  DriverSettings driver(const Field& f) const {
    DriverSettings d;
    const Map m = map(f, &kDriverKeys, "a map with one of 'table', 'ramp', 'sine'");
    if (m.entries.size() != 1) fail(f, quote(f.path) + " needs exactly one of 'table', 'ramp', 'sine'");
    const Entry& e = m.entries.front();
    if (e.name() == "table") {
      d.kind = DriverSettings::Kind::Table;
      d.table = load_table(e.value);
    } else if (e.name() == "ramp") {
      d.kind = DriverSettings::Kind::Ramp;
      const Map r = map(e.value, &kRampKeys, "a map with 't0', 't1', 'from', 'to'");
      for (const char* k : {"t0", "t1", "to"})
        if (!r.find(k)) fail(e.value, quote(e.value.path) + " needs '" + k + "'");
      for (const Entry& v : r.entries) {
        if (v.name() == "t0") d.t0 = number(v.value, Bound::non_negative);
        if (v.name() == "t1") d.t1 = number(v.value, Bound::positive);
        if (v.name() == "from") d.from = number(v.value);
        if (v.name() == "to") d.to = number(v.value);
      }
      if (!(d.t1 > d.t0)) fail(r.find("t1")->value, quote(e.value.path + ".t1") + " must be after t0");
    } else {
      d.kind = DriverSettings::Kind::Sine;
      const Map r = map(e.value, &kSineKeys, "a map with 'amplitude', 'frequency_hz', 'phase_deg', 'offset'");
      for (const char* k : {"amplitude", "frequency_hz"})
        if (!r.find(k)) fail(e.value, quote(e.value.path) + " needs '" + k + "'");
      for (const Entry& v : r.entries) {
        if (v.name() == "amplitude") d.amplitude = number(v.value);
        if (v.name() == "frequency_hz") d.frequency_hz = number(v.value, Bound::positive);
        if (v.name() == "phase_deg") d.phase_deg = number(v.value);
        if (v.name() == "offset") d.offset = number(v.value);
      }
    }
    return d;
  }

  SpeedControlSettings speed_control(const Field& f) const {
    SpeedControlSettings sc;
    const Map m = map(f, &kSpeedControlKeys, "a map of speed-control settings");
    const Entry* kmh = m.find("speed_km_h");
    const Entry* ms = m.find("speed_m_s");
    if (!kmh == !ms) fail(f, quote(f.path) + " needs exactly one of 'speed_km_h' and 'speed_m_s'");
    sc.speed = kmh ? number(kmh->value, Bound::non_negative) / 3.6 : number(ms->value, Bound::non_negative);
    if (const Entry* e = m.find("kp")) sc.kp = number(e->value, Bound::non_negative);
    if (const Entry* e = m.find("ki")) sc.ki = number(e->value, Bound::non_negative);
    if (const Entry* e = m.find("driven")) sc.driven = names(e->value);
    return sc;
  }

  ReferenceSettings reference(const Field& f, const std::string& base_dir) const {
    ReferenceSettings r;
    const Map m = map(f, &kReferenceKeys, "a map of reference settings");
    const Entry* values = m.find("values");
    const Entry* file = m.find("file");
    if (!m.find("output")) fail(f, quote(f.path) + " needs 'output' (bodies, joints, points or channels)");
    if (!m.find("columns")) fail(f, quote(f.path) + " needs 'columns'");
    if (!values == !file) fail(f, quote(f.path) + " needs exactly one of 'values' and 'file'");
    for (const Entry& e : m.entries) {
      const std::string& key = e.name();
      if (key == "output") r.output = choice(e.value, "output", kReferenceOutputs);
      if (key == "columns") r.columns = names(e.value);
      if (key == "source") r.source = text(e.value, "a text");
      if (key == "file") {
        const fs::path path = text(e.value, "a file path");
        r.file = (path.is_absolute() ? path : fs::path(base_dir) / path).string();
      }
    }
    if (r.columns.empty()) fail(m.find("columns")->value, quote(f.path + ".columns") + " needs at least one column");
    if (values) {
      const std::vector<Field> rows = list(values->value, "a list of rows [t, values...]");
      if (rows.empty()) fail(values->value, quote(values->value.path) + " needs at least one row");
      for (const Field& row : rows) {
        if (!row.node.IsSequence() || row.node.size() != r.columns.size() + 1)
          fail_type(row, "a row [t, " + std::to_string(r.columns.size()) + " values]");
        std::vector<double> v;
        for (const Field& cell : items(row)) v.push_back(number(cell));
        if (!r.values.empty() && v[0] <= r.values.back()[0]) fail(row, quote(row.path) + ": times must increase strictly");
        r.values.push_back(std::move(v));
      }
    }
    return r;
  }

  SolverSettings solver(const Field& f, const SourceLocation& section) const {
    SolverSettings s;
    s.step_where = s.max_step_where = section;
    for (const Entry& e : map(f, &kSolverKeys, "a map of solver settings").entries) {
      const std::string& key = e.name();
      const Field& v = e.value;
      if (key == "method")
        s.method = *method_from_name(choice(v, "method", method_names()));
      else if (key == "integrator")
        s.integrator = *integrator_from_name(choice(v, "integrator", integrator_names()));
      else if (key == "linear")
        s.linear = *linear_solver_from_name(choice(v, "linear solver", linear_solver_names()));
      else if (key == "tolerance")
        s.tolerance = number(v, Bound::positive);
      else if (key == "step")
        s.step = number(v, Bound::positive), s.step_where = where(e);
      else if (key == "max_step")
        s.max_step = number(v, Bound::non_negative), s.max_step_where = where(e);  // 0: no limit
      else if (key == "projection_tolerance")
        s.projection_tolerance = number(v, Bound::positive);
      else if (key == "max_projection_iterations")
        s.max_projection_iterations = positive_integer(v);
      else if (key == "projection_stall_factor")
        fail(e.key, "solver.projection_stall_factor was removed: projections now stop at the tolerance or at the "
                    "rounding floor of the state, and singular poses are reported, not accepted by a factor (README "
                    "\"The solver\"); delete the key");
      else if (key == "baumgarte_alpha")
        s.baumgarte_alpha = number(v, Bound::non_negative);
      else if (key == "baumgarte_beta")
        s.baumgarte_beta = number(v, Bound::non_negative);
    }
    return s;
  }

  OutputSettings outputs(const Field& f, const SourceLocation& section) const {
    OutputSettings o;
    o.every_where = section;
    for (const Entry& e : map(f, &kOutputKeys, "a map of output settings").entries) {
      const std::string& key = e.name();
      if (key == "every")
        o.every = number(e.value, Bound::positive), o.every_where = where(e);
      else if (key == "bodies")
        selection(e.value, o.all_bodies, o.bodies);
      else if (key == "joints")
        selection(e.value, o.all_joints, o.joints);
      else if (key == "points")
        for (const Entry& p : map(e.value, nullptr, "a map of point names").entries) o.points.push_back(point(p));
      else if (key == "channels")
        o.channels = boolean(e.value);
      else if (key == "reactions")
        selection(e.value, o.all_reactions, o.reactions);
    }
    return o;
  }

  PointOutput point(const Entry& e) const {
    const Map m = map(e.value, &kPointKeys, "a map with 'link' and 'xyz'");
    PointOutput p;
    p.name = e.name();
    p.where = where(e);
    const Entry* link = m.find("link");
    if (!link) fail(e.key, quote(e.key.path) + " needs a 'link'");
    p.link = text(link->value, "a link name");
    if (const Entry* xyz = m.find("xyz")) p.xyz = vec3(xyz->value);
    return p;
  }

  RenderSettings render(const Field& f) const {
    RenderSettings r;
    static const Keys known = {"enabled", "fps", "width", "height", "camera.mode", "camera.position", "camera.target", "camera.fov",
                               "camera.link", "camera.offset", "camera.radius", "camera.height", "camera.period", "overlay.time",
                               "overlay.channel", "shadows", "level_of_detail", "ground", "ground_height", "samples",
                               "compression", "up"};
    std::vector<std::pair<std::string, Entry>> settings;
    flatten(map(f, nullptr, "a map of render settings"), "", settings);
    const Entry* mode_entry = nullptr;
    for (const auto& [key, e] : settings) {
      if (!contains(known, key)) fail(e.key, "unknown key " + quote(e.key.path) + " (known: " + join(known) + ")");
      const Field& v = e.value;
      if (key == "enabled") r.enabled = boolean(v);
      else if (key == "fps") r.fps = number(v, Bound::positive);
      else if (key == "width" || key == "height") {
        const int n = positive_integer(v);
        if (n < 16 || n > 8192) fail(v, quote(v.path) + " must be between 16 and 8192 pixels, not " + std::to_string(n));
        (key == "width" ? r.width : r.height) = n;
      } else if (key == "camera.mode") {
        mode_entry = &e;
        const std::string m = choice(v, "camera mode", {"fixed", "follow", "orbit"});
        r.camera_mode = m == "fixed" ? RenderSettings::CameraMode::Fixed
                        : m == "follow" ? RenderSettings::CameraMode::Follow
                                        : RenderSettings::CameraMode::Orbit;
      } else if (key == "camera.position") r.camera_position = vec3(v);
      else if (key == "camera.target") r.camera_target = vec3(v);
      else if (key == "camera.fov") {
        r.fov_deg = number(v);
        if (!(r.fov_deg > 1 && r.fov_deg < 179)) fail(v, quote(v.path) + " must be between 1 and 179 degrees, not " + yaml_text(v.node));
      } else if (key == "camera.link") r.follow_link = text(v, "a link name");
      else if (key == "camera.offset") r.follow_offset = vec3(v);
      else if (key == "camera.radius") r.orbit_radius = number(v, Bound::positive);
      else if (key == "camera.height") r.orbit_height = number(v);
      else if (key == "camera.period") r.orbit_period = number(v, Bound::positive);
      else if (key == "overlay.time") r.overlay_time = boolean(v);
      else if (key == "overlay.channel") r.overlay_channel = text(v, "a joints.csv column (JOINT.q or JOINT.qd)");
      else if (key == "shadows") r.shadows = boolean(v);
      else if (key == "level_of_detail") r.level_of_detail = boolean(v);
      else if (key == "ground") r.ground = boolean(v);
      else if (key == "ground_height") r.ground_height = number(v);
      else if (key == "samples") r.samples = positive_integer(v);
      else if (key == "compression") {
        int level = -1;
        if (!v.node.IsScalar() || !YAML::convert<int>::decode(v.node, level) || level < 0 || level > 9)
          fail_type(v, "a deflate level 0 .. 9");
        r.compression = level;
      } else if (key == "up") {
        r.up = vec3(v);
        if (!(r.up.norm() > 0)) fail(v, quote(v.path) + " must not be the zero vector");
      }
    }
    if (r.camera_mode == RenderSettings::CameraMode::Follow && r.follow_link.empty())
      fail(mode_entry->value, "render.camera.mode follow needs render.camera.link (the link the camera follows)");
    return r;
  }

  // The kinds model_overrides may address: the built-in ones (model_overrides.hpp), then the
  // elements read by their kinds (force_element_table(): their numbers()).
  static Keys override_elements() {
    Keys out = model_override_elements();
    for (const ModelElementKind* k : model_element_kinds()) out.emplace_back(k->tag());
    return out;
  }
  static Keys override_attributes(const std::string& element) {
    if (const ModelElementKind* k = find_model_element_kind(element)) {
      Keys out;
      for (const ElementNumber& n : k->numbers()) out.push_back(n.attribute);
      return out;
    }
    return model_override_attributes(element);
  }
  static int override_arity(const std::string& element, const std::string& attribute) {
    if (const ModelElementKind* k = find_model_element_kind(element)) {
      for (const ElementNumber& n : k->numbers())
        if (n.attribute == attribute) return n.count;
      return 1;
    }
    return model_override_arity(element, attribute);
  }

  // model_overrides: nested maps (or dotted keys) down to ELEMENT.NAME.ATTRIBUTE = value; kinds and
  // attributes checked here, names against the model (model_overrides.hpp).
  void model_overrides(const Field& f, const Keys& prefix, std::vector<ModelOverride>& out) const {
    for (const Entry& e : map(f, nullptr, "a map ELEMENT: {NAME: {ATTRIBUTE: value}}").entries) {
      Keys path = prefix;
      std::stringstream split(e.name());
      for (std::string segment; std::getline(split, segment, '.');) path.push_back(segment);
      if (e.name().empty() || e.name().back() == '.' || std::find(path.begin(), path.end(), "") != path.end())
        fail(e.key, "an empty name in " + quote(e.key.path));
      const std::string& element = path[0];
      const Keys attrs = override_attributes(element);
      if (attrs.empty())
        fail(e.key, "unknown model element kind " + quote(element) + " in " + quote(e.key.path) + " (known: " + join(override_elements()) + ")");
      std::string attribute;
      for (size_t i = 2; i < path.size(); ++i) attribute += (i > 2 ? "." : "") + path[i];
      const bool known_attribute = contains(attrs, attribute);
      const bool tire_group = element == "tire" && path.size() == 4;  // tire.NAME.GROUP.ATTR
      const bool tire_group_map = element == "tire" && path.size() == 3 && !known_attribute && e.value.node.IsMap();
      if (path.size() > 2 && !known_attribute && !tire_group && !tire_group_map)
        fail(e.key, "unknown attribute " + quote(attribute) + " of " + element + " in " + quote(e.key.path) + " (known: " + join(attrs) +
                        (element == "tire" ? "; or GROUP.ATTR of a tyre's child element, e.g. vertical.stiffness" : "") + ")");
      if (e.value.node.IsMap()) {
        if (path.size() >= 3 && !tire_group_map) fail_type(e.value, "a value");
        model_overrides(e.value, path, out);
        continue;
      }
      if (path.size() < 3 || (element == "tire" && path.size() == 3 && !known_attribute))
        fail(e.key, quote(e.key.path) + " needs " + (path.size() < 2 ? "an element name and " : "") + "an attribute (" + element + ": " +
                        join(attrs) + (element == "tire" ? ", or GROUP.ATTR" : "") + ")");
      ModelOverride o;
      for (size_t i = 0; i < path.size(); ++i) o.key += (i ? "." : "") + path[i];
      o.element = element;
      o.name = path[1];
      o.attribute = attribute;
      o.where = where(e);
      if (override_arity(element, attribute) == 3) {
        const Vec3 v = vec3(e.value);
        o.values = {v.x(), v.y(), v.z()};
      } else {
        o.values = {number(e.value)};
      }
      o.text = yaml_text(e.value.node);
      out.push_back(std::move(o));
    }
  }

  // Render settings other than 'enabled' as text under dotted keys ("camera.position").
  // The render block's settings by dotted key: nested maps and dotted keys ("camera.fov") alike.
  void flatten(const Map& m, const std::string& prefix, std::vector<std::pair<std::string, Entry>>& out) const {
    for (const Entry& e : m.entries) {
      const std::string key = prefix + e.name();
      if (e.value.node.IsMap()) {
        flatten(map(e.value, nullptr, "a map"), key + ".", out);
        continue;
      }
      for (const auto& [k, first] : out)
        if (k == key) fail(e.key, "duplicate key " + quote(e.key.path));
      out.emplace_back(key, e);
    }
  }
};

}  // namespace

const std::vector<std::string>& known_effects() {
  // The registered force elements' names (dynamics/force_element_table.cpp), in its order: only
  // what is implemented, so an effect that is accepted computes something.
  static const std::vector<std::string> effects = [] {
    std::vector<std::string> names;
    for (const ForceElementEntry& row : force_element_table())
      if (!row.name.empty()) names.emplace_back(row.name);
    return names;
  }();
  return effects;
}

Scene parse_scene_file(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_scene_string(read_regular_file(path), path, fs::path(path).parent_path().string(), overrides);
}

Scene parse_scene_string(const std::string& yaml, const std::string& file, const std::string& base_dir,
                         const std::vector<std::string>& overrides) {
  YAML::Node root = load_document(yaml, file);
  std::set<std::string> written;
  for (const std::string& o : overrides) apply_override(root, o, written);
  check_expanded_size(root, file);
  return Reader(file, std::move(written)).scene(root, base_dir);
}

void write_scene_copy(const std::string& scene_path, const Scene& scene, const std::string& destination) {
  YAML::Node root = load_document(read_regular_file(scene_path), scene_path);
  root["model"] = fs::absolute(scene.model).lexically_normal().string();
  if (!scene.loops.empty()) root["loops"] = fs::absolute(scene.loops).lexically_normal().string();
  if (scene.reference && !scene.reference->file.empty() && root["reference"] && root["reference"]["file"])
    root["reference"]["file"] = fs::absolute(scene.reference->file).lexically_normal().string();
  YAML::Emitter out;
  out << root;
  // The model values in effect, from the file's block and --set alike (summary.json has the same
  // with the file's values): comments, so that the copy with summary.json's overrides is the run.
  std::string applied;
  for (const ModelOverride& o : scene.model_overrides)
    applied += "#   model_overrides." + SourceLocation::one_line(o.key) + " = " + SourceLocation::one_line(o.text) + "  (" + o.where.prefix() + ")\n";
  if (!applied.empty()) applied = "# model overrides in effect (the model file on disk is unchanged):\n" + applied;
  write_file_atomic(destination, "# copy of " + SourceLocation::one_line(scene_path) +
                                     " written by loopsim run (model and reference paths made absolute)\n" + applied + out.c_str() + "\n");
}

}  // namespace loopsim
