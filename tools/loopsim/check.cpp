// loopsim check MODEL.urdf [--json] [--strict] [--package-path DIR]... [--loops SIDECAR]
//                          [--fixed-base | --floating-base]
// The model as the paper's Table 1 shows it, plus what a user needs to trust it: Grübler's count
// against the rank of Φ_q, singularity of the zero pose, and every redundant row by name.
#include <iomanip>
#include <iostream>
#include <map>
#include <cmath>
#include <charconv>
#include <sstream>

#include "commands.hpp"
#include "parse/urdf.hpp"
#include "io/model_report.hpp"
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
  const auto types = constraints_by_type(model);
  const auto outside = absolute_meshes(model);
  const BaseReport base = base_report(model);
  const bool floating = base.floating;
  const std::string& root_name = base.root_link;

  if (o.json) {
    std::cout << model_report_json(model, rep, diag) << "\n";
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
  std::string listed;
  for (const ElementCount& c : force_element_counts(model))
    if (c.count) listed += (listed.empty() ? "" : ", ") + std::to_string(c.count) + " " + c.label;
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
