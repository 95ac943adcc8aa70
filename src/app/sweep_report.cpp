// sweep_report: sweep.csv, the table, the Pareto front, the work-precision diagram and missing.txt
// from the collected rows (see sweep_report.hpp).
#include "app/sweep_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

#include "app/sweep_sensitivity.hpp"
#include "app/sweep_text.hpp"
#include "render/plot.hpp"

namespace loopsim::sweep {

namespace fs = std::filesystem;

namespace {
constexpr double kNaN = Row::NaN;
}  // namespace

void write_sweep_csv(const Plan& p, const Collected& c, const fs::path& path) {
  std::ofstream f(path);
  std::vector<std::string> header = {"id"};
  header.insert(header.end(), p.columns.begin(), p.columns.end());
  for (const char* h : {"status", "error", "error_source", "worst_column", "worst_t", "wall_time_s", "cpu_time_s", "steps", "rhs_evaluations", "factorizations",
                        "projection_iterations", "max_position_violation"})
    header.push_back(h);
  for (const auto& col : p.error_columns) header.insert(header.end(), {csv_field("error_" + col), csv_field("rel_error_" + col)});
  for (const auto& m : c.metric_names) header.push_back(csv_field(m));
  header.push_back("message");
  f << join(header, ",") << "\n";
  for (const Row& r : c.rows) {
    std::vector<std::string> v = {csv_field(r.id)};
    for (const auto& k : p.columns) v.push_back(csv_field(r.values.count(k) ? r.values.at(k) : ""));
    v.insert(v.end(), {r.status, full(r.error), csv_field(r.error_source), csv_field(r.worst_column), full(r.worst_t), full(r.wall), full(r.cpu), integer(r.steps), integer(r.rhs),
                       integer(r.factorizations), integer(r.projection_iterations), full(r.max_pi)});
    for (const auto& col : p.error_columns) {
      const ColumnError* e = column_error(r, col);
      v.push_back(e ? full(e->max_abs) : "");
      v.push_back(e && e->reference_range > 0 ? full(e->max_abs / e->reference_range) : "");
    }
    for (const auto& m : c.metric_names) v.push_back(full(metric(r, m)));
    v.push_back(csv_field(r.message));
    f << join(v, ",") << "\n";
  }
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

// The unit of an output column from its name (loopsim's CSVs spell it as a suffix).
std::string unit_of(const std::string& column) {
  auto ends = [&](const char* suffix) {
    const std::string x = suffix;
    return column.size() >= x.size() && column.compare(column.size() - x.size(), x.size(), x) == 0;
  };
  if (ends("_deg_s")) return "deg/s";
  if (ends("_m_s2")) return "m/s^2";
  if (ends("_m_s")) return "m/s";
  if (ends("_deg")) return "deg";
  if (ends("_n")) return "N";
  if (ends("_g")) return "g";
  if (ends("_m")) return "m";
  if (ends(".x") || ends(".y") || ends(".z")) return "m";
  if (ends(".vx") || ends(".vy") || ends(".vz")) return "m/s";
  if (ends(".qw") || ends(".qx") || ends(".qy") || ends(".qz")) return "1";
  return "its unit";
}

namespace {

bool drawable(const Row& r) { return r.status == "ok" && std::isfinite(r.error) && r.error > 0 && r.cpu > 0; }

}  // namespace

std::string write_work_precision_diagram(const Plan& p, const Collected& c, const fs::path& path) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<const Row*>> by_series;
  std::vector<std::string> not_drawn;
  for (const Row& r : c.rows) {
    if (!by_series.count(r.series)) order.push_back(r.series);
    by_series[r.series];
    if (drawable(r))
      by_series[r.series].push_back(&r);
    else
      not_drawn.push_back(r.id + " (" + (r.status == "ok" ? std::string("no error") : r.status) + ")");
  }
  render::Figure f;
  f.width = 1100;
  f.height = 760;
  f.title = "work-precision: " + fs::path(p.scene).stem().string() + " (" + std::to_string(c.rows.size()) + " runs)";
  render::Panel panel;
  std::string ptitle = "error against the scene's reference block";
  if (!p.scene_reference) {
    std::vector<std::string> short_settings;
    if (p.reference_run)
      for (const auto& s : p.reference_run->settings) short_settings.push_back(s.rfind("solver.", 0) == 0 ? s.substr(7) : s);
    ptitle = "max abs difference in " + p.reference_output + ".csv from the reference run (" + join(short_settings, " ") + ")";
  }
  if (!not_drawn.empty()) {
    std::string list;
    for (size_t i = 0; i < not_drawn.size() && list.size() < 90; ++i) list += (i ? ", " : "") + not_drawn[i];
    if (list.size() >= 90 && not_drawn.size() > 1) list += ", ...";
    ptitle += "; not drawn: " + list;
  }
  // One panel for the old figure (the largest difference over every column), or one per
  // --error-columns column, in that column's unit.
  bool any = false;
  auto add_panel = [&](const std::string& title, const std::string& ylabel, const std::function<double(const Row&)>& y) {
    render::Panel panel;
    panel.title = title;
    panel.x.label = "CPU time [s]";
    panel.x.log = true;
    panel.y.label = ylabel;
    panel.y.log = true;
    for (const auto& name : order) {
      auto pts = by_series[name];
      std::stable_sort(pts.begin(), pts.end(), [](const Row* a, const Row* b) { return a->accuracy > b->accuracy; });
      render::Series s;
      s.label = name;
      s.markers = true;
      for (const Row* r : pts) {
        s.x.push_back(r->cpu);
        s.y.push_back(y(*r));
        any = any || (std::isfinite(s.y.back()) && s.y.back() > 0);
      }
      panel.series.push_back(std::move(s));
    }
    f.panels.push_back(std::move(panel));
  };
  if (p.error_columns.empty()) {
    add_panel(ptitle, "max abs error", [](const Row& r) { return r.error; });
  } else {
    f.height = 0;  // 300 px per panel
    const auto semicolon = ptitle.find(';');
    const std::string against = p.scene_reference ? "the scene's reference block"
                                                  : ptitle.substr(ptitle.find("from ") + 5, semicolon == std::string::npos ? std::string::npos
                                                                                                                           : semicolon - ptitle.find("from ") - 5);
    for (size_t i = 0; i < p.error_columns.size(); ++i) {
      const std::string& col = p.error_columns[i];
      add_panel("max abs difference in " + col + " from " + against + (i == 0 && semicolon != std::string::npos ? ptitle.substr(semicolon) : ""),
                "abs error in " + col + " [" + unit_of(col) + "]",
                [&col](const Row& r) {
                  const ColumnError* e = column_error(r, col);
                  return e ? e->max_abs : kNaN;
                });
    }
  }
  if (!any) return "  work_precision.png not written: no run with an error to draw";
  try {
    render::write_figure_png(path.string(), f);
  } catch (const std::exception& e) {
    return std::string("  work_precision.png not written: ") + e.what();
  }
  return "  diagram: " + path.string();
}

std::string settings_of(const Plan& p, const Row& r) {
  std::vector<std::string> s;
  for (const auto& k : p.columns)
    if (r.values.count(k) && !r.values.at(k).empty()) s.push_back(k + "=" + r.values.at(k));
  return s.empty() ? "scene settings" : join(s, " ");
}

void print_table(const Plan& p, const Collected& c, std::ostream& out) {
  std::vector<std::string> head = {"id"};
  for (const auto& k : p.columns) head.push_back(k.rfind("solver.", 0) == 0 ? k.substr(7) : k);
  head.insert(head.end(), {"status", "error"});
  for (const auto& col : p.error_columns) head.push_back(col + " [" + unit_of(col) + "]");
  for (const char* h : {"cpu s", "wall s", "steps", "rhs", "factor.", "proj.it", "max pi", "worst at"}) head.push_back(h);
  std::vector<std::vector<std::string>> cells;
  for (const Row& r : c.rows) {
    std::vector<std::string> v = {r.id};
    for (const auto& k : p.columns) v.push_back(r.values.count(k) && !r.values.at(k).empty() ? r.values.at(k) : "-");
    v.insert(v.end(), {r.status, fmt(r.error)});
    for (const auto& col : p.error_columns) {
      const ColumnError* e = column_error(r, col);
      v.push_back(e ? fmt(e->max_abs) : "-");
    }
    v.insert(v.end(), {fmt(r.cpu, 4), fmt(r.wall, 4), integer(r.steps), integer(r.rhs), integer(r.factorizations),
                       integer(r.projection_iterations), fmt(r.max_pi),
                       r.worst_column.empty() ? std::string() : r.worst_column + " t=" + fmt(r.worst_t, 4)});
    cells.push_back(std::move(v));
  }
  std::vector<size_t> w(head.size());
  for (size_t i = 0; i < head.size(); ++i) {
    w[i] = head[i].size();
    for (const auto& v : cells) w[i] = std::max(w[i], v[i].size());
  }
  const size_t first_number = 1 + p.columns.size() + 1;  // after id, the settings and status
  auto line = [&](const std::vector<std::string>& v) {
    std::string s = " ";
    for (size_t i = 0; i < v.size(); ++i) {
      const std::string pad(w[i] - v[i].size(), ' ');
      s += " " + (i >= first_number && i + 1 < v.size() ? pad + v[i] : v[i] + pad);
    }
    while (!s.empty() && s.back() == ' ') s.pop_back();
    out << s << "\n";
  };
  line(head);
  for (const auto& v : cells) line(v);
  for (const Row& r : c.rows)
    if (r.status != "ok") out << "  " << r.id << " " << r.status << ": " << r.message << "\n";
}

ParetoFront pareto_front(const std::vector<Row>& rows) {
  ParetoFront front;
  std::vector<const Row*> ok;
  for (const Row& r : rows)
    if (r.status == "ok" && std::isfinite(r.error) && std::isfinite(r.cpu)) ok.push_back(&r);
  if (ok.empty()) return front;
  front.measured = true;
  double worst = 0, best = std::numeric_limits<double>::infinity();
  for (const Row* r : ok) worst = std::max(worst, r->error), best = std::min(best, r->error);
  int k = worst > 0.1 ? static_cast<int>(std::ceil(std::log10(worst) - 1e-12)) : -1;
  const int k_end = best > 0 ? static_cast<int>(std::floor(std::log10(best) + 1e-12)) : -16;
  for (; k >= std::max(k_end, -16); --k) {
    const double level = std::pow(10.0, k);
    const Row* cheapest = nullptr;
    for (const Row* r : ok)
      if (r->error <= level * (1 + 1e-12) && (!cheapest || r->cpu < cheapest->cpu)) cheapest = r;
    if (!cheapest) break;
    front.points.push_back({k, cheapest});
  }
  return front;
}

void print_pareto(const Plan& p, const ParetoFront& front, std::ostream& out, const fs::path& csv) {
  std::ofstream f(csv);
  f << "level,id,cpu_time_s,error,settings\n";
  if (!front.measured) {
    out << "Pareto front: no run with a measured error.\n";
    return;
  }
  out << "Pareto front (the cheapest run, by CPU time, reaching each accuracy):\n";
  for (const ParetoPoint& pt : front.points) {
    const Row* cheapest = pt.run;
    char lv[16];
    std::snprintf(lv, sizeof lv, "1e%+03d", pt.exponent);
    out << "  error <= " << lv << ": " << cheapest->id << "  (" << settings_of(p, *cheapest) << ")  CPU " << fmt(cheapest->cpu, 3)
        << " s, error " << fmt(cheapest->error) << "\n";
    f << lv << "," << csv_field(cheapest->id) << "," << full(cheapest->cpu) << "," << full(cheapest->error) << ","
      << csv_field(settings_of(p, *cheapest)) << "\n";
  }
}

SweepReport report_sweep(const Plan& p, const fs::path& out_dir, std::ostream& text) {
  SweepReport rep;
  rep.collected = collect_rows(p);
  const Collected& c = rep.collected;
  // An --error-columns name no run compared (known only now for points, joints and bodies): bad
  // input, before anything is written; the runs stay, to be collected again with the right name.
  for (const std::string& col : p.error_columns) {
    const Row* compared = nullptr;
    bool found = false;
    for (const Row& r : c.rows) {
      if (!r.column_errors.empty() && !compared) compared = &r;
      found = found || column_error(r, col);
    }
    if (compared && !found) {
      std::vector<std::string> names;
      for (const ColumnError& e : compared->column_errors) names.push_back(e.column);
      throw BadInput("--error-columns: no run compared a column '" + col + "' (compared: " + join(names, ", ") + ")");
    }
  }
  fs::create_directories(out_dir);
  write_sweep_csv(p, c, out_dir / "sweep.csv");
  const std::string diagram = write_work_precision_diagram(p, c, out_dir / "work_precision.png");
  std::ostringstream out;
  size_t n_ok = 0;
  for (const Row& r : c.rows) n_ok += r.status == "ok";
  out << "loopsim sweep " << p.scene << ": " << c.rows.size() << " runs, " << n_ok << " ok, " << c.rows.size() - n_ok << " not";
  out << ".\n  " << c.reference_note << ".\n";
  if (!p.step_note.empty()) out << "  " << p.step_note << ".\n";
  print_table(p, c, out);
  print_pareto(p, pareto_front(c.rows), out, out_dir / "pareto.csv");
  const std::string sensitivity = write_sensitivity(p, c, out_dir, out);
  out << "  table: " << (out_dir / "sweep.csv").string() << "\n" << diagram << "\n";
  if (!sensitivity.empty()) out << sensitivity << "\n";
  text << out.str();
  // Runs not done (no summary.json, or one that never finished) and failed runs: their commands
  // in missing.txt, for `parallel < missing.txt` or a Slurm array; `--resume` runs them here.
  std::vector<std::string> missing;
  std::vector<const RunSpec*> redo;
  if (p.reference_run && !c.reference_ok) redo.push_back(&*p.reference_run);
  for (size_t i = 0; i < c.rows.size(); ++i) {
    if (c.rows[i].status == "missing") missing.push_back(c.rows[i].id);
    if (c.rows[i].status == "missing" || c.rows[i].status == "failed") redo.push_back(&p.runs[i]);
  }
  std::error_code ec;
  fs::remove(out_dir / "missing.txt", ec);
  if (!redo.empty() && !p.exe.empty()) {
    std::ofstream f(out_dir / "missing.txt");
    for (const RunSpec* r : redo) f << job_line(p, *r) << "\n";
  }
  if (!c.reference_ok) {
    rep.failed = true;
    rep.error = "loopsim sweep:0: error: the reference run did not succeed; no error could be measured";
    return rep;
  }
  if (!missing.empty()) {
    std::string ids;
    for (size_t i = 0; i < missing.size() && i < 10; ++i) ids += (i ? ", " : "") + missing[i];
    if (missing.size() > 10) ids += ", ...";
    rep.failed = true;
    rep.error = "loopsim sweep:0: error: " + std::to_string(missing.size()) + " of " + std::to_string(c.rows.size()) + " runs missing (" + ids +
                "): not in the table; run them (" +
                (p.exe.empty() ? std::string("the sweep again with --resume") : (out_dir / "missing.txt").string() + ", or the sweep again with --resume") +
                "), then collect again";
    return rep;
  }
  if (n_ok == 0) {
    rep.failed = true;
    rep.error = "loopsim sweep:0: error: every run failed";
  }
  return rep;
}

}  // namespace loopsim::sweep
