// loopsim check MODEL.urdf [--json] [--strict] [--package-path DIR]... [--loops SIDECAR]
//                          [--fixed-base | --floating-base]
// The model as the paper's Table 1 shows it, plus what a user needs to trust it: Grübler's count
// against the rank of Φ_q, singularity of the zero pose, and every redundant row by name.
#include <iomanip>
#include <iostream>
#include <map>
#include <cmath>
#include <charconv>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "parse/urdf.hpp"
#include "solver/mobility.hpp"

namespace loopsim::cli {

namespace {

struct Options {
  std::string model;
  bool json = false;
  bool strict = false;
  std::vector<std::string> package_path;
  std::string loops;
  bool floating_base = false, fixed_base = false;
  std::vector<std::string> pose;  // JOINT=VALUE
};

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

struct TypeCount {
  int count = 0, rows_each = 0, loops = 0;
};

// Rows grouped by joint type in a fixed order (the paper's table lists types, not joints).
std::vector<std::pair<std::string, TypeCount>> by_type(const Model& m) {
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

int run(const Options& o) {
  Diagnostics diag;
  UrdfOptions uo;
  uo.strict = o.strict;
  uo.package_path = o.package_path;
  uo.loops_file = o.loops;
  uo.base = o.floating_base ? BaseMode::Floating : BaseMode::Fixed;
  Model model;
  MobilityReport rep;
  try {
    model = load_model(o.model, uo, diag);
    MobilityOptions mo;
    for (const std::string& item : o.pose) {
      const auto eq = item.find('=');
      double value = 0.0;
      const char* first = eq == std::string::npos ? nullptr : item.data() + eq + 1;
      const auto [end, ec] = first ? std::from_chars(first, item.data() + item.size(), value) : std::from_chars_result{nullptr, std::errc::invalid_argument};
      if (!first || ec != std::errc() || end != item.data() + item.size() || !std::isfinite(value))
        throw InputError(SourceLocation{"--pose", 0}, "'" + item + "' is not JOINT=VALUE with a finite number (rad or m)");
      const std::string name = item.substr(0, eq);
      if (model.find_tree_joint(name) < 0)
        throw InputError(SourceLocation{"--pose", 0}, "'" + name + "' is not a tree joint of " + o.model);
      mo.pose[name] = value;
    }
    rep = analyze_mobility(model, mo);
  } catch (const InputError& e) {
    for (const auto& w : diag.warnings) std::cerr << w.str() << "\n";
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  }
  for (const auto& w : diag.warnings) std::cerr << w.str() << "\n";
  const auto types = by_type(model);
  // Meshes named by absolute or file:// paths: allowed, but the model then reads files outside its
  // folder and packages, which a user should see before running a model from elsewhere.
  std::vector<std::pair<std::string, std::string>> outside;  // link, path as written
  for (const Link& l : model.links)
    for (const VisualSpec& v : l.visuals) {
      const std::string& uri = v.geometry.mesh_uri;
      if (v.geometry.kind == GeometrySpec::Kind::Mesh && (uri.rfind("file://", 0) == 0 || (!uri.empty() && uri[0] == '/')))
        outside.emplace_back(l.name, uri);
    }
  // The base: with --floating-base a floating joint from a world link to the file's root link.
  std::string root_name = model.links[model.root_link].name;
  bool floating = false;
  for (const JointSpec& t : model.tree_joints)
    if (t.spelling == "floating base") {
      floating = true;
      root_name = t.child;
    }

  if (o.json) {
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
    j["force_elements"] = {{"spring_dampers", model.spring_dampers.size()},
                           {"bump_stops", model.bump_stops.size()},
                           {"antiroll_bars", model.antiroll_bars.size()},
                           {"tires", model.tires.size()}};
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
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }

  std::ostringstream out;
  auto line = [&](const std::string& left, const std::string& right) {
    out << "  " << std::left << std::setw(34) << left << (left.size() >= 34 ? "  " : "") << right << "\n";
  };
  out << "model '" << model.name << "' (" << model.file << ")\n";
  out << "Bodies\n";
  line(std::to_string(model.nb()) + " bodies", "ngc = " + std::to_string(model.nb()) + " x 6 = " + std::to_string(rep.ngc));
  if (!model.merged.empty()) line(std::to_string(model.merged.size()) + " fixed joints merged", "0 rows");
  out << "Constraints\n";
  for (const auto& [name, c] : types) {
    std::string left = name == "driver" ? "drivers (rheonomic)" : name + (name == "mimic" || name == "coupling" ? "" : " joints");
    if (c.loops) left += " (" + std::to_string(c.loops) + (c.loops == 1 ? " loop)" : " loops)");
    line(left, std::to_string(c.count) + " x " + std::to_string(c.rows_each) + " = " + std::to_string(c.count * c.rows_each));
  }
  line("", "ncn = " + std::to_string(rep.ncn));
  const std::vector<std::pair<std::string, size_t>> elements = {{"spring-dampers", model.spring_dampers.size()},
                                                                {"bump stops", model.bump_stops.size()},
                                                                {"anti-roll bars", model.antiroll_bars.size()},
                                                                {"tyres", model.tires.size()}};
  std::string listed;
  for (const auto& [what, count] : elements)
    if (count) listed += (listed.empty() ? "" : ", ") + std::to_string(count) + " " + what;
  if (!listed.empty()) out << "Force elements: " << listed << "\n";
  if (model.nb() == 0) out << "  no moving body: every link is welded to the ground (loopsim run refuses the model)\n";
  bool any_loop = false;
  for (const Joint& l : model.joints) any_loop |= l.is_loop;
  if (any_loop || !model.couplings.empty()) {
    out << "Closures read\n";
    for (const Joint& l : model.joints)
      if (l.is_loop)
        line("loop '" + l.name + "' (" + std::string(to_string(l.type)) + ")", spelling_label(l) + ", " + l.where.prefix());
    for (const Coupling& c : model.couplings)
      line(c.spelling + " '" + c.name + "'", c.where.prefix());
  }
  if (floating)
    out << "Base: floating (root link '" << root_name << "' free: 6 coordinates, 0 rows; --fixed-base welds it)\n";
  else
    out << "Base: fixed (root link '" << root_name << "' welded to the ground; --floating-base frees it)\n";
  out << "D.O.F. (Gruebler) = " << rep.ngc << " - " << rep.ncn << " = " << rep.dof_grubler << "\n";
  out << "D.O.F. (rank of Phi_q) = " << rep.ngc << " - " << rep.rank << " = " << rep.dof_rank << "\n";
  if (!rep.closed_at_zero)
    out << "  the " << (o.pose.empty() ? "zero" : "given (--pose)") << " pose violates the loops by " << rep.zero_pose_residual << "; assembled in "
        << rep.assembly.iterations << " damped Newton steps (residual " << rep.assembly.residual << ")\n";
  if (rep.singular_at_zero)
    out << "  the assembled " << (o.pose.empty() ? "zero" : "given") << " pose is singular: rank " << rep.rank_at_zero << ", D.O.F. " << rep.dof_at_zero
        << " there; the generic rank " << rep.rank << " was found at nearby assembled poses\n";
  if (rep.redundant_rows.empty()) {
    out << "Redundant rows: none\n";
  } else {
    out << "Redundant rows (" << rep.redundant_rows.size() << ", dependent on the rows before them):\n";
    for (int r : rep.redundant_rows) out << "  " << model.row_labels[r] << "\n";
  }
  if (!outside.empty()) {
    out << "Meshes by absolute path (read from outside the model's folder and packages):\n";
    for (const auto& [link, uri] : outside) out << "  link '" << link << "': " << uri << "\n";
  }
  std::cout << out.str();
  return kExitOk;
}

}  // namespace

std::function<int()> add_check(CLI::App& app) {
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("check", "Print the model's bodies, constraint rows and degrees of freedom (like Table 1 of the paper)");
  cmd->add_option("model", opts->model, "URDF file (with loop-closing elements)")->required();
  cmd->add_flag("--json", opts->json, "Print the report as a JSON object");
  cmd->add_flag("--strict", opts->strict, "Treat warnings (unknown elements, unread closures, repaired inertias and masses, missing meshes) as errors");
  cmd->add_option("--pose", opts->pose, "Start assembly from this tree joint value, JOINT=VALUE in rad or m (repeatable; others at zero)");
  cmd->add_option("--loops", opts->loops, "An Extended URDF loop sidecar (YAML/JSON with closed_loop, type, name_mot) to read with the URDF");
  auto* floating = cmd->add_flag("--floating-base", opts->floating_base, "The root link is free (a floating joint to the world)");
  auto* fixed = cmd->add_flag("--fixed-base", opts->fixed_base, "The root link is welded to the ground (the default)");
  floating->excludes(fixed);
  cmd->add_option("--package-path", opts->package_path, "Folder searched for package:// resources (repeatable)");
  return [opts] { return run(*opts); };
}

}  // namespace loopsim::cli
