// summary.json <-> RunSummary (run_summary.hpp): the key order of the file and the tolerant reader.
#include "app/run_summary.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "common/error.hpp"

namespace loopsim {

namespace {

using json = nlohmann::ordered_json;

// NaN (and inf) as JSON null.
json number(double x) { return std::isfinite(x) ? json(x) : json(); }

[[noreturn]] void malformed(const std::string& key, const char* what) {
  throw RunSummaryError("", "\"" + key + "\" is not " + what);
}

bool has(const json& j, const char* key) { return j.is_object() && j.contains(key) && !j[key].is_null(); }

// A number: missing, null or not a number reads as `otherwise` (as the sweep has always read them).
double number_at(const json& j, const char* key, double otherwise = RunSummary::NaN) {
  return has(j, key) && j[key].is_number() ? j[key].get<double>() : otherwise;
}
long count_at(const json& j, const char* key) { return has(j, key) && j[key].is_number() ? j[key].get<long>() : -1; }

std::string string_at(const json& j, const char* key) {
  if (!has(j, key)) return {};
  if (!j[key].is_string()) malformed(key, "a string");
  return j[key].get<std::string>();
}

bool bool_at(const json& j, const char* key) {
  if (!has(j, key)) return false;
  if (!j[key].is_boolean()) malformed(key, "true or false");
  return j[key].get<bool>();
}

const json& object_at(const json& j, const char* key) {
  if (!j[key].is_object()) malformed(key, "an object");
  return j[key];
}

const json& array_at(const json& j, const char* key) {
  if (!j[key].is_array()) malformed(key, "an array");
  return j[key];
}

constexpr const char* kIsoFigures[] = {"t50_s", "steady_state", "response_time_s", "peak_value", "peak_time_s", "overshoot"};

json iso_to_json(const StepResponseMetrics& r) {
  json m = {{"t50_s", number(r.t50)},
            {"steady_state", number(r.steady_state)},
            {"response_time_s", number(r.response_time)},
            {"peak_value", number(r.peak_value)},
            {"peak_time_s", number(r.peak_time)},
            {"overshoot", number(r.overshoot)},
            {"settled", r.settled}};
  if (!r.note.empty()) m["note"] = r.note;
  return m;
}

StepResponseMetrics iso_from_json(const json& m) {
  StepResponseMetrics r;
  double* fields[] = {&r.t50, &r.steady_state, &r.response_time, &r.peak_value, &r.peak_time, &r.overshoot};
  for (size_t i = 0; i < std::size(kIsoFigures); ++i) *fields[i] = number_at(m, kIsoFigures[i]);
  r.settled = bool_at(m, "settled");
  r.note = string_at(m, "note");
  return r;
}

json reference_to_json(const ReferenceErrorRecord& x) {
  if (!x.failure.empty()) return {{"failure", x.failure}};
  const ReferenceError& e = x.error;
  json re = json::object();
  re["max_abs"] = number(e.max_abs);
  re["worst_column"] = e.worst_column;
  re["worst_t"] = number(e.worst_t);
  re["source"] = e.source;
  re["output"] = e.output;
  re["rows"] = e.rows;
  re["columns"] = e.columns;
  auto& pc = re["per_column"] = json::array();
  for (const ColumnError& c : e.per_column)
    pc.push_back({{"column", c.column}, {"max_abs", number(c.max_abs)}, {"worst_t", number(c.worst_t)},
                  {"reference_range", number(c.reference_range)}});
  if (!x.file.empty()) re["file"] = x.file;
  return re;
}

ReferenceErrorRecord reference_from_json(const json& re) {
  ReferenceErrorRecord x;
  if (re.contains("failure")) {
    x.failure = string_at(re, "failure");
    return x;
  }
  ReferenceError& e = x.error;
  e.max_abs = number_at(re, "max_abs");
  e.worst_column = string_at(re, "worst_column");
  e.worst_t = number_at(re, "worst_t");
  e.source = string_at(re, "source");
  e.output = string_at(re, "output");
  e.rows = static_cast<std::size_t>(std::max(0L, count_at(re, "rows")));
  e.columns = static_cast<std::size_t>(std::max(0L, count_at(re, "columns")));
  if (has(re, "per_column"))
    for (const json& c : array_at(re, "per_column")) {
      if (!c.is_object()) malformed("per_column", "an array of objects");
      ColumnError ce;
      ce.column = string_at(c, "column");
      ce.max_abs = number_at(c, "max_abs");
      ce.worst_t = number_at(c, "worst_t");
      ce.reference_range = number_at(c, "reference_range", 0.0);
      e.per_column.push_back(ce);
    }
  x.file = string_at(re, "file");
  return x;
}

}  // namespace

RunSummaryError::RunSummaryError(const std::string& file, const std::string& detail)
    : std::runtime_error((file.empty() ? std::string() : SourceLocation{file, 0}.prefix() + ": error: ") +
                         "not a readable run summary: " + SourceLocation::one_line(detail)),
      detail_(detail) {}

json to_json(const RunSummary& s) {
  json j;
  j["status"] = s.status;
  const bool failed = s.status == "failed";
  if (failed && !s.failure_key_last) j["failure"] = s.failure;
  if (!s.interrupted_by.empty()) j["interrupted_by"] = s.interrupted_by;
  if (s.status == "running") {  // the run has only begun: what is running, and where
    j["scene"] = s.scene;
    j["pid"] = s.pid;
    return j;
  }
  j["scene"] = s.scene;
  j["model"] = s.model;
  j["method"] = s.method;
  j["integrator"] = s.integrator;
  j["linear_solver"] = s.linear_solver;
  j["tolerance"] = number(s.tolerance);
  j["step"] = number(s.step);
  j["projection_tolerance"] = number(s.projection_tolerance);
  if (s.overrides) j["overrides"] = *s.overrides;
  // The model values this run used instead of the file's: key, value, where it was given, and
  // each matched element with its value in the file.
  auto& mo = j["model_overrides"] = json::array();
  for (const ModelOverrideRecord& a : s.model_overrides) {
    json x;
    x["key"] = a.key;
    x["value"] = a.value;
    x["given_at"] = a.given_at;
    auto& el = x["elements"] = json::array();
    for (const auto& e : a.elements)
      el.push_back({{"name", e.name}, {"file_value", e.file_value.size() == 1 ? json(e.file_value[0]) : json(e.file_value)}});
    mo.push_back(std::move(x));
  }
  const RunStats& st = s.stats;
  j["t_end"] = number(s.t_end);
  j["duration"] = number(s.duration);
  j["wall_time_s"] = number(st.wall_time_s);
  j["cpu_time_s"] = number(st.cpu_time_s);
  j["steps"] = st.steps;
  j["rejected_steps"] = st.rejected_steps;
  j["rhs_evaluations"] = st.rhs_evaluations;
  j["factorizations"] = st.factorizations;
  j["projection_iterations"] = st.projection_iterations;
  j["position_iterations"] = st.position_iterations;
  j["velocity_iterations"] = st.velocity_iterations;
  j["projections_at_floor"] = st.projections_at_floor;
  j["singular_steps"] = st.singular_steps;
  j["singular_passages"] = st.singular_passages;
  j["max_singular_velocity_violation"] = number(st.max_singular_velocity_violation);
  j["jacobian_evaluations"] = st.jacobian_evaluations;
  j["newton_iterations"] = st.newton_iterations;
  j["max_position_violation"] = number(st.max_position_violation);
  j["max_velocity_violation"] = number(st.max_velocity_violation);
  j["mechanical_energy_initial"] = number(s.mechanical_energy_initial);
  j["mechanical_energy_final"] = number(s.mechanical_energy_final);
  j["energy_conserved_by_the_effects"] = st.energy_tracked;
  if (st.energy_tracked) {
    j["energy_initial"] = number(st.energy_initial);
    j["energy_final"] = number(st.energy_final);
    j["max_energy_drift"] = number(st.max_energy_drift);
  }
  j["ngc"] = s.ngc;
  j["ncn"] = s.ncn;
  j["dof"] = s.dof;
  if (s.initial_state) {
    const InitialStateRecord& i = *s.initial_state;
    json& x = j["initial_state"] = json::object();
    x["chassis_com_height_m"] = number(i.chassis_com_height_m);
    x["chassis_frame_height_m"] = number(i.chassis_frame_height_m);
    x["fz_fl_n"] = number(i.fz_fl_n);
    x["fz_fr_n"] = number(i.fz_fr_n);
    x["fz_rl_n"] = number(i.fz_rl_n);
    x["fz_rr_n"] = number(i.fz_rr_n);
    if (i.equilibrium) {
      x["equilibrium_iterations"] = i.equilibrium_iterations;
      x["equilibrium_force_residual_n"] = number(i.equilibrium_force_residual_n);
    }
  }
  if (s.iso7401) {
    json& m = j["iso7401"] = json::object();
    for (const auto& [name, r] : *s.iso7401) m[name] = iso_to_json(r);
  }
  if (s.reference_error) j["reference_error"] = reference_to_json(*s.reference_error);
  if (failed && s.failure_key_last) j["failure"] = s.failure;
  return j;
}

RunSummary run_summary_from_json(const json& j) {
  if (!j.is_object()) throw RunSummaryError("", "the file is not a JSON object");
  RunSummary s;
  s.status = string_at(j, "status");
  s.failure = string_at(j, "failure");
  if (j.contains("failure")) {
    // Right after status, or (a late failure) elsewhere.
    bool after_status = false;
    const char* previous = "";
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it.key() == "failure") after_status = std::string(previous) == "status";
      previous = it.key().c_str();
    }
    s.failure_key_last = !after_status;
  }
  s.interrupted_by = string_at(j, "interrupted_by");
  s.pid = count_at(j, "pid");
  s.scene = string_at(j, "scene");
  s.model = string_at(j, "model");
  s.method = string_at(j, "method");
  s.integrator = string_at(j, "integrator");
  s.linear_solver = string_at(j, "linear_solver");
  s.tolerance = number_at(j, "tolerance");
  s.step = number_at(j, "step");
  s.projection_tolerance = number_at(j, "projection_tolerance");
  if (has(j, "overrides")) {
    s.overrides.emplace();
    for (const json& o : array_at(j, "overrides")) {
      if (!o.is_string()) malformed("overrides", "an array of strings");
      s.overrides->push_back(o.get<std::string>());
    }
  }
  if (has(j, "model_overrides"))
    for (const json& x : array_at(j, "model_overrides")) {
      if (!x.is_object()) malformed("model_overrides", "an array of objects");
      ModelOverrideRecord a;
      a.key = string_at(x, "key");
      a.value = string_at(x, "value");
      a.given_at = string_at(x, "given_at");
      if (has(x, "elements"))
        for (const json& e : array_at(x, "elements")) {
          if (!e.is_object()) malformed("elements", "an array of objects");
          ModelOverrideRecord::Element el;
          el.name = string_at(e, "name");
          if (has(e, "file_value")) {
            const json& v = e["file_value"];
            if (v.is_number())
              el.file_value = {v.get<double>()};
            else if (v.is_array() && std::all_of(v.begin(), v.end(), [](const json& n) { return n.is_number(); }))
              el.file_value = v.get<std::vector<double>>();
            else
              malformed("file_value", "a number or an array of numbers");
          }
          a.elements.push_back(std::move(el));
        }
      s.model_overrides.push_back(std::move(a));
    }
  s.t_end = number_at(j, "t_end");
  s.duration = number_at(j, "duration");
  RunStats& st = s.stats;
  st.wall_time_s = number_at(j, "wall_time_s");
  st.cpu_time_s = number_at(j, "cpu_time_s");
  st.steps = count_at(j, "steps");
  st.rejected_steps = count_at(j, "rejected_steps");
  st.rhs_evaluations = count_at(j, "rhs_evaluations");
  st.factorizations = count_at(j, "factorizations");
  st.position_projections = -1;  // not in the file
  st.projection_iterations = count_at(j, "projection_iterations");
  st.position_iterations = count_at(j, "position_iterations");
  st.velocity_iterations = count_at(j, "velocity_iterations");
  st.projections_at_floor = count_at(j, "projections_at_floor");
  st.singular_steps = count_at(j, "singular_steps");
  st.singular_passages = count_at(j, "singular_passages");
  st.max_singular_velocity_violation = number_at(j, "max_singular_velocity_violation");
  st.jacobian_evaluations = count_at(j, "jacobian_evaluations");
  st.newton_iterations = count_at(j, "newton_iterations");
  st.max_position_violation = number_at(j, "max_position_violation");
  st.max_velocity_violation = number_at(j, "max_velocity_violation");
  s.mechanical_energy_initial = number_at(j, "mechanical_energy_initial");
  s.mechanical_energy_final = number_at(j, "mechanical_energy_final");
  st.energy_tracked = bool_at(j, "energy_conserved_by_the_effects");
  st.energy_initial = number_at(j, "energy_initial");
  st.energy_final = number_at(j, "energy_final");
  st.max_energy_drift = number_at(j, "max_energy_drift");
  s.ngc = count_at(j, "ngc");
  s.ncn = count_at(j, "ncn");
  s.dof = count_at(j, "dof");
  if (has(j, "initial_state")) {
    const json& x = object_at(j, "initial_state");
    InitialStateRecord i;
    i.chassis_com_height_m = number_at(x, "chassis_com_height_m");
    i.chassis_frame_height_m = number_at(x, "chassis_frame_height_m");
    i.fz_fl_n = number_at(x, "fz_fl_n");
    i.fz_fr_n = number_at(x, "fz_fr_n");
    i.fz_rl_n = number_at(x, "fz_rl_n");
    i.fz_rr_n = number_at(x, "fz_rr_n");
    i.equilibrium = x.contains("equilibrium_iterations");
    i.equilibrium_iterations = count_at(x, "equilibrium_iterations");
    i.equilibrium_force_residual_n = number_at(x, "equilibrium_force_residual_n");
    s.initial_state = i;
  }
  if (has(j, "iso7401")) {
    s.iso7401.emplace();
    for (const auto& [channel, figures] : object_at(j, "iso7401").items()) {
      if (!figures.is_object()) malformed("iso7401." + channel, "an object");
      s.iso7401->emplace_back(channel, iso_from_json(figures));
    }
  }
  if (has(j, "reference_error")) s.reference_error = reference_from_json(object_at(j, "reference_error"));
  return s;
}

std::optional<RunSummary> read_run_summary(const std::filesystem::path& dir) {
  const std::string file = (dir / "summary.json").string();
  std::ifstream in(file);
  if (!in) return std::nullopt;
  json j;
  try {
    j = json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw RunSummaryError(file, e.what());
  }
  try {
    return run_summary_from_json(j);
  } catch (const RunSummaryError& e) {
    throw RunSummaryError(file, e.detail());
  }
}

std::string run_summary_text(const RunSummary& s) { return to_json(s).dump(2) + "\n"; }

}  // namespace loopsim
