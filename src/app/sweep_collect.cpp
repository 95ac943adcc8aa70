// sweep_collect: the runs' folders read back into rows with their errors; the plans of --collect
// and --resume (see sweep_collect.hpp).
#include "app/sweep_collect.hpp"

#include <algorithm>
#include <fstream>

#include "app/sweep_text.hpp"
#include "common/error.hpp"
#include "parse/scene_yaml.hpp"

namespace loopsim::sweep {

namespace fs = std::filesystem;
constexpr double kNaN = Row::NaN;

const ColumnError* column_error(const Row& r, const std::string& column) {
  for (const ColumnError& e : r.column_errors)
    if (e.column == column) return &e;
  return nullptr;
}

double metric(const Row& r, const std::string& name) {
  for (const auto& [n, v] : r.metrics)
    if (n == name) return v;
  return kNaN;
}

namespace {

// The ISO 7401 step-steer figures of a summary as metric columns ("yaw_rate_deg_s.steady_state").
std::vector<std::pair<std::string, double>> iso_metrics(const RunSummary& s) {
  std::vector<std::pair<std::string, double>> m;
  if (!s.iso7401) return m;
  for (const auto& [channel, r] : *s.iso7401) {
    m.emplace_back(channel + ".steady_state", r.steady_state);
    m.emplace_back(channel + ".response_time_s", r.response_time);
    m.emplace_back(channel + ".peak_value", r.peak_value);
    m.emplace_back(channel + ".peak_time_s", r.peak_time);
    m.emplace_back(channel + ".overshoot", r.overshoot);
  }
  return m;
}

// DIR/summary.json, or why there is none to use.
std::optional<RunSummary> read_summary(const fs::path& dir, std::string& why) {
  try {
    auto s = read_run_summary(dir);
    if (!s) why = "no summary.json in " + dir.string() + " (not run, or not finished)";
    return s;
  } catch (const RunSummaryError& e) {
    why = "unreadable summary.json: " + e.detail();
    return std::nullopt;
  }
}

// The last line of the run's log (its error message), if any.
std::string last_log_line(const fs::path& dir) {
  std::ifstream in(dir / "log.txt");
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// Fills a row from its run folder's summary.json (not the error).
}  // namespace

void read_row(Row& row) {
  std::string why;
  const auto s = read_summary(row.dir, why);
  if (!s) {
    row.status = "missing";
    row.message = why;
    if (const std::string l = last_log_line(row.dir); !l.empty()) row.message += "; log: " + l;
    return;
  }
  const std::string status = s->status.empty() ? "failed" : s->status;
  row.status = status == "ok" ? "ok" : "failed";
  if (status == "running" || status == "interrupted")  // killed, or stopped by a signal
    row.message = "not finished (summary.json says " + status + ")";
  else if (row.status == "failed")
    row.message = s->failure.empty() ? "the run failed" : s->failure;
  row.wall = s->stats.wall_time_s;
  row.cpu = s->stats.cpu_time_s;
  row.steps = s->stats.steps;
  row.rhs = s->stats.rhs_evaluations;
  row.factorizations = s->stats.factorizations;
  row.projection_iterations = s->stats.projection_iterations;
  row.max_pi = s->stats.max_position_violation;
  row.method = s->method;
  row.integrator = s->integrator;
  row.tolerance = s->tolerance;
  row.step = s->step;
  row.accuracy = is_fixed_step(row.integrator) ? row.step : row.tolerance;
  if (row.status == "ok") row.metrics = iso_metrics(*s);
}

namespace {

// The scene copy of a run folder with its overrides (for the reference block).
std::optional<Scene> scene_of_run(const fs::path& dir) {
  try {
    const auto s = read_run_summary(dir);
    if (!s) return std::nullopt;
    return parse_scene_file((dir / "scene.yaml").string(), s->overrides.value_or(std::vector<std::string>{}));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void error_from_scene_reference(Row& row) {
  std::string why;
  const auto s = read_summary(row.dir, why);
  if (s && s->reference_error) {
    const ReferenceErrorRecord& x = *s->reference_error;
    if (!x.failure.empty()) {
      row.status = "error";
      row.message = x.failure;
      row.error_source = "scene reference";
      return;
    }
    row.error = x.error.max_abs;
    row.column_errors = x.error.per_column;
    row.worst_column = x.error.worst_column;
    row.worst_t = x.error.worst_t;
    row.error_source = "scene reference: " + (x.error.source.empty() ? std::string("the scene's reference block") : x.error.source);
    return;
  }
  // A run folder from a loopsim without the comparison in run: compare here.
  const auto scene = scene_of_run(row.dir);
  if (!scene || !scene->reference) {
    row.status = "error";
    row.message = "the run has no reference_error in summary.json and its scene.yaml no reference block";
    return;
  }
  try {
    const ReferenceError e = compare_with_reference(*scene->reference, row.dir.string());
    row.error = e.max_abs;
    row.column_errors = e.per_column;
    row.worst_column = e.worst_column;
    row.worst_t = e.worst_t;
    row.error_source = "scene reference: " + e.source;
  } catch (const InputError& e) {
    row.status = "error";
    row.message = e.what();
  }
}


}  // namespace

Collected collect_rows(const Plan& p) {
  Collected c;
  std::optional<Row> ref;
  if (p.reference_run) {
    ref = Row{};
    ref->id = p.reference_run->id;
    ref->dir = p.reference_run->dir;
    read_row(*ref);
    c.reference_ok = ref->status == "ok";
    c.reference_note = "errors against " + p.reference_description;
    if (!c.reference_ok)
      c.reference_note += "\n  THE REFERENCE RUN " + ref->dir.string() + " is " + ref->status + ": " + ref->message +
                          (ref->status == "missing" ? " (it must finish before --collect)" : "");
  } else {
    c.reference_note = "errors against " + p.reference_description;
  }
  std::vector<std::string> series_keys;
  for (const auto& k : p.columns)
    if (k != kTolerance && k != kStep) series_keys.push_back(k);
  for (const RunSpec& r : p.runs) {
    Row row;
    row.id = r.id;
    row.dir = r.dir;
    row.values = r.values;
    read_row(row);
    if (row.status == "ok" && p.no_reference) {
      row.error_source = "none (a parameter study)";
    } else if (row.status == "ok") {
      if (p.scene_reference) {
        error_from_scene_reference(row);
      } else if (!c.reference_ok) {
        row.error_source = "reference run " + ref->status;
      } else {
        row.error_source = "reference run (" + join(p.reference_run->settings, " ") + ") on " + p.reference_output + ".csv";
        try {
          const ReferenceError e = compare_runs(row.dir.string(), ref->dir.string(), p.reference_output);
          row.error = e.max_abs;
          row.column_errors = e.per_column;
          row.worst_column = e.worst_column;
          row.worst_t = e.worst_t;
        } catch (const InputError& e) {
          row.status = "error";
          row.message = e.what();
        }
      }
    }
    std::vector<std::string> label;
    for (const auto& k : series_keys) label.push_back(row.values[k]);
    row.series = label.empty() ? (row.method.empty() ? std::string("runs") : row.method + ", " + row.integrator) : join(label, ", ");
    for (const auto& [name, v] : row.metrics)
      if (std::find(c.metric_names.begin(), c.metric_names.end(), name) == c.metric_names.end()) c.metric_names.push_back(name);
    c.rows.push_back(std::move(row));
  }
  return c;
}

Plan plan_from_run_dirs(const std::vector<fs::path>& dirs) {
  Plan p;
  std::vector<std::pair<fs::path, std::vector<std::string>>> runs;
  std::optional<fs::path> reference;
  for (const fs::path& d : dirs) {
    if (d.filename() == "reference") {
      reference = d;
      continue;
    }
    std::vector<std::string> sets;
    std::string why;
    if (const auto s = read_summary(d, why); s && s->overrides) {
      sets = *s->overrides;
      if (p.scene.empty()) p.scene = s->scene;
    }
    runs.emplace_back(d, sets);
  }
  if (runs.empty()) throw BadInput("--collect: no run folders (folders with summary.json) found");
  // KEY=VALUE per run; keys that are not the same in all runs are the grid.
  std::vector<std::map<std::string, std::string>> kv(runs.size());
  std::vector<std::string> keys;
  for (size_t i = 0; i < runs.size(); ++i)
    for (const auto& s : runs[i].second) {
      const auto eq = s.find('=');
      if (eq == std::string::npos) continue;
      const std::string k = s.substr(0, eq);
      kv[i][k] = s.substr(eq + 1);
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
    }
  for (const auto& k : keys) {
    bool varies = false;
    for (size_t i = 0; i < runs.size(); ++i)
      if (!kv[i].count(k) || !kv[0].count(k) || kv[i][k] != kv[0][k]) varies = true;
    if (varies) p.columns.push_back(k);
  }
  // The accuracy keys after the others, as a planned sweep writes them.
  std::stable_partition(p.columns.begin(), p.columns.end(), [](const std::string& k) { return k != kTolerance && k != kStep; });
  for (size_t i = 0; i < runs.size(); ++i) {
    RunSpec r;
    r.dir = runs[i].first;
    r.id = r.dir.filename().string();
    for (const auto& k : p.columns) r.values[k] = kv[i].count(k) ? kv[i][k] : "";
    p.runs.push_back(std::move(r));
  }
  std::sort(p.runs.begin(), p.runs.end(), [](const RunSpec& a, const RunSpec& b) { return a.id < b.id; });
  p.inputs = p.columns;
  if (reference) {
    RunSpec r;
    r.id = "reference";
    r.dir = *reference;
    // Its settings: its overrides, less those every run shares (the sweep's fixed --set values).
    std::string why;
    if (const auto s = read_summary(*reference, why); s && s->overrides)
      for (const auto& o : *s->overrides) {
        const auto eq = o.find('=');
        const std::string k = o.substr(0, eq), v = eq == std::string::npos ? "" : o.substr(eq + 1);
        bool shared = true;
        for (const auto& m : kv) shared = shared && m.count(k) && m.at(k) == v;
        if (!shared) r.settings.push_back(o);
      }
    p.reference_run = r;
    const auto scene = scene_of_run(*reference);
    p.reference_output = scene ? first_csv_output(*scene) : "";
    if (p.reference_output.empty()) throw BadInput("--collect: cannot tell which CSV to compare from " + (*reference / "scene.yaml").string());
    p.reference_description = "the reference run " + reference->string() + ", compared on " + p.reference_output + ".csv";
  } else if (const auto scene = scene_of_run(p.runs.front().dir); scene && !scene->reference) {
    // A parameter study's runs: nothing to measure an error against.
    p.no_reference = true;
    p.reference_description = "nothing: the runs' scene has no reference block and no run folder is named 'reference'";
  } else {
    p.scene_reference = true;
    p.reference_description = "the scene's reference block (no run folder named 'reference' among the folders)";
  }
  return p;
}

CollectTarget plan_for_collect(const std::vector<std::string>& folders, const std::string& error_columns, const std::string& out) {
  std::vector<fs::path> dirs;
  std::optional<Plan> plan;
  fs::path default_out;
  for (const std::string& a : folders) {
    const fs::path d = fs::absolute(a).lexically_normal();
    if (!fs::is_directory(d)) throw BadInput("--collect '" + a + "': no such folder");
    if (fs::exists(d / "plan.json")) {
      if (folders.size() > 1) throw BadInput("--collect '" + a + "': a sweep folder (with plan.json) must be collected alone");
      plan = plan_from_json(d / "plan.json");
      default_out = d;
    } else if (fs::exists(d / "summary.json") || fs::exists(d / "scene.yaml") || fs::exists(d / "log.txt")) {
      dirs.push_back(d);
    } else if (fs::is_directory(d / "runs")) {
      for (const auto& e : fs::directory_iterator(d / "runs"))
        if (e.is_directory()) dirs.push_back(e.path());
      default_out = d;
    } else {
      throw BadInput("--collect '" + a + "': neither a sweep folder (plan.json, runs/) nor a run folder (summary.json)");
    }
  }
  if (!plan) {
    plan = plan_from_run_dirs(dirs);
    if (default_out.empty()) {
      const fs::path parent = dirs.front().parent_path();
      default_out = parent.filename() == "runs" ? parent.parent_path() : parent;
    }
  }
  if (!error_columns.empty()) plan->error_columns = parse_error_columns(error_columns);
  return {std::move(*plan), out.empty() ? default_out : fs::absolute(out)};
}

std::set<std::string> runs_done_for_resume(const Plan& p) {
  if (!fs::exists(p.base / "plan.json"))
    throw BadInput("--resume: " + (p.base / "plan.json").string() + " does not exist (no sweep to resume in this folder; check --out)");
  const Plan old = plan_from_json(p.base / "plan.json");
  if (const std::string why = plan_difference(old, p); !why.empty())
    throw BadInput("--resume: " + (p.base / "plan.json").string() + " is another plan (" + why +
                   "); resume with the arguments that made it, or choose another --out");
  std::vector<const RunSpec*> all;
  if (p.reference_run) all.push_back(&*p.reference_run);
  for (const auto& r : p.runs) all.push_back(&r);
  std::set<std::string> done;
  for (const RunSpec* r : all) {
    Row row;
    row.dir = r->dir;
    read_row(row);
    if (row.status == "ok") done.insert(r->id);
  }
  return done;
}

}  // namespace loopsim::sweep
