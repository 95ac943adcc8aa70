// app/sweep_collect and app/sweep_report: rows read back from hand-written run folders (an ok run
// with its error against the scene's reference block, a failed one, a missing one, one still
// running), the report's verdict on them, and the Pareto front of a hand-made table.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "app/sweep_collect.hpp"
#include "app/sweep_report.hpp"
#include "test_util.hpp"

namespace loopsim::sweep {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("loopsim_test_sweep_collect_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_file(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

// A plan of four runs on a scene with a reference block, as plan.json would give it.
Plan four_runs(const fs::path& base) {
  Plan p;
  p.base = base;
  p.scene = (base / "scene.yaml").string();
  p.columns = {"solver.tolerance"};
  p.inputs = p.columns;
  p.scene_reference = true;
  p.reference_description = "the scene's reference block (points.csv: C.x; inline values)";
  const std::vector<std::string> ids = {"001_tol1e-4", "002_tol1e-6", "003_tol1e-8", "004_tol1e-10"};
  const std::vector<std::string> tol = {"1e-4", "1e-6", "1e-8", "1e-10"};
  for (size_t i = 0; i < ids.size(); ++i) {
    RunSpec r;
    r.id = ids[i];
    r.dir = base / "runs" / ids[i];
    r.settings = {"solver.tolerance=" + tol[i]};
    r.values["solver.tolerance"] = tol[i];
    p.runs.push_back(r);
  }
  // 001: ok, with its error against the reference block in summary.json.
  write_file(p.runs[0].dir / "summary.json", R"({
  "status": "ok",
  "scene": "scene.yaml",
  "method": "mlp",
  "integrator": "dopri5",
  "tolerance": 1e-4,
  "step": 1e-3,
  "wall_time_s": 0.75,
  "cpu_time_s": 0.5,
  "steps": 120,
  "rhs_evaluations": 840,
  "factorizations": 850,
  "projection_iterations": 30,
  "max_position_violation": 1e-11,
  "reference_error": {"max_abs": 2.5e-5, "worst_column": "C.x", "worst_t": 0.3, "source": "inline values", "output": "points",
                      "rows": 11, "columns": ["C.x"],
                      "per_column": [{"column": "C.x", "max_abs": 2.5e-5, "worst_t": 0.3, "reference_range": 0.5}]}
}
)");
  // 002: failed.
  write_file(p.runs[1].dir / "summary.json", R"({"status": "failed", "failure": "t = 0.125 s: position projection did not converge",
  "method": "mlp", "integrator": "dopri5", "tolerance": 1e-6, "cpu_time_s": 0.25, "steps": 40})");
  // 003: never finished writing a summary; its log says why.
  write_file(p.runs[2].dir / "log.txt", "starting\nscene.yaml:3: error: out of memory\n\n");
  // 004: still running (or killed): only the first summary.
  write_file(p.runs[3].dir / "summary.json", R"({"status": "running", "scene": "scene.yaml", "pid": 4242})");
  return p;
}

TEST(SweepCollect, RowsFromRunFolders) {
  const fs::path base = fresh_dir("rows");
  const Plan p = four_runs(base);
  const Collected c = collect_rows(p);
  ASSERT_EQ(c.rows.size(), 4u);
  EXPECT_TRUE(c.reference_ok);

  const Row& ok = c.rows[0];
  EXPECT_EQ(ok.status, "ok");
  EXPECT_DOUBLE_EQ(ok.error, 2.5e-5);
  EXPECT_EQ(ok.worst_column, "C.x");
  EXPECT_DOUBLE_EQ(ok.worst_t, 0.3);
  EXPECT_EQ(ok.error_source, "scene reference: inline values");
  EXPECT_DOUBLE_EQ(ok.cpu, 0.5);
  EXPECT_DOUBLE_EQ(ok.wall, 0.75);
  EXPECT_EQ(ok.steps, 120);
  EXPECT_DOUBLE_EQ(ok.accuracy, 1e-4);  // adaptive: the tolerance
  ASSERT_NE(column_error(ok, "C.x"), nullptr);
  EXPECT_DOUBLE_EQ(column_error(ok, "C.x")->reference_range, 0.5);
  EXPECT_EQ(column_error(ok, "C.y"), nullptr);
  EXPECT_EQ(ok.series, "mlp, dopri5");  // no grid key but the accuracy: the method and integrator

  const Row& failed = c.rows[1];
  EXPECT_EQ(failed.status, "failed");
  EXPECT_EQ(failed.message, "t = 0.125 s: position projection did not converge");
  EXPECT_TRUE(std::isnan(failed.error));
  EXPECT_DOUBLE_EQ(failed.cpu, 0.25);
  EXPECT_EQ(failed.rhs, -1);  // not in the file

  const Row& missing = c.rows[2];
  EXPECT_EQ(missing.status, "missing");
  EXPECT_EQ(missing.message, "no summary.json in " + p.runs[2].dir.string() + " (not run, or not finished); log: scene.yaml:3: error: out of memory");

  const Row& running = c.rows[3];
  EXPECT_EQ(running.status, "failed");
  EXPECT_EQ(running.message, "not finished (summary.json says running)");
  fs::remove_all(base);
}

TEST(SweepCollect, ReportCountsTheMissingRun) {
  const fs::path base = fresh_dir("report");
  const Plan p = four_runs(base);
  std::ostringstream text;
  const SweepReport r = report_sweep(p, base, text);
  EXPECT_TRUE(r.failed);
  EXPECT_EQ(r.error, "loopsim sweep:0: error: 1 of 4 runs missing (003_tol1e-8): not in the table; run them (the sweep again with --resume), then collect again");
  EXPECT_EQ(text.str().rfind("loopsim sweep " + p.scene + ": 4 runs, 1 ok, 3 not.\n", 0), 0u) << text.str();
  EXPECT_NE(text.str().find("error <= 1e-04: 001_tol1e-4  (solver.tolerance=1e-4)  CPU 0.5 s, error 2.5e-05"), std::string::npos) << text.str();
  std::ifstream csv(base / "sweep.csv");
  std::string header, first;
  std::getline(csv, header);
  std::getline(csv, first);
  EXPECT_EQ(header.rfind("id,solver.tolerance,status,error,", 0), 0u) << header;
  EXPECT_EQ(first.rfind("001_tol1e-4,1e-4,ok,2.5e-05,", 0), 0u) << first;
  EXPECT_FALSE(fs::exists(base / "missing.txt"));  // no executable in the plan: no commands to write
  fs::remove_all(base);
}

TEST(SweepCollect, EveryRunFinishedIsNotAFailure) {
  const fs::path base = fresh_dir("done");
  Plan p = four_runs(base);
  p.runs.resize(1);
  std::ostringstream text;
  const SweepReport r = report_sweep(p, base, text);
  EXPECT_FALSE(r.failed) << r.error;
  EXPECT_EQ(r.error, "");
  fs::remove_all(base);
}

Row measured(const std::string& id, double cpu, double error, const std::string& status = "ok") {
  Row r;
  r.id = id;
  r.status = status;
  r.cpu = cpu;
  r.error = error;
  return r;
}

TEST(SweepPareto, CheapestRunPerDecade) {
  const std::vector<Row> rows = {
      measured("A", 1.0, 3e-2), measured("B", 0.2, 5e-2), measured("C", 2.0, 4e-4), measured("D", 5.0, 2e-4),
      measured("E", 0.1, 0.5),
      measured("F", 0.01, 1e-9, "failed"),              // not ok: not on the front
      measured("G", 0.01, Row::NaN),                    // no error: not on the front
  };
  const ParetoFront f = pareto_front(rows);
  ASSERT_TRUE(f.measured);
  // 1e0: E is the cheapest of all; 1e-1: B beats A, C and D; 1e-2 and 1e-3: only C and D reach
  // them, C the cheaper; 1e-4: nobody (D is 2e-4), which ends the front.
  ASSERT_EQ(f.points.size(), 4u);
  const std::vector<std::pair<int, std::string>> expected = {{0, "E"}, {-1, "B"}, {-2, "C"}, {-3, "C"}};
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(f.points[i].exponent, expected[i].first) << i;
    EXPECT_EQ(f.points[i].run->id, expected[i].second) << i;
  }
  // Every front run is dominated by none: no other ok run is both cheaper and at least as accurate.
  for (const ParetoPoint& pt : f.points)
    for (const Row& r : rows)
      if (r.status == "ok" && std::isfinite(r.error)) {
        EXPECT_FALSE(r.cpu < pt.run->cpu && r.error <= pt.run->error) << r.id << " dominates " << pt.run->id;
      }
}

TEST(SweepPareto, FrontStartsAtOneTenthWhenEveryErrorIsSmaller) {
  const std::vector<Row> rows = {measured("a", 1.0, 3e-3), measured("b", 3.0, 3e-4)};  // the front points into them
  const ParetoFront f = pareto_front(rows);
  // 1e-1 and 1e-2: a, the cheaper; 1e-3: only b; 1e-4: nobody.
  ASSERT_EQ(f.points.size(), 3u);
  EXPECT_EQ(f.points[0].exponent, -1);
  EXPECT_EQ(f.points[0].run->id, "a");
  EXPECT_EQ(f.points[1].run->id, "a");
  EXPECT_EQ(f.points[2].exponent, -3);
  EXPECT_EQ(f.points[2].run->id, "b");
}

TEST(SweepPareto, NothingMeasuredNoFront) {
  const ParetoFront f = pareto_front({measured("a", 1.0, Row::NaN), measured("b", 1.0, 1e-3, "failed")});
  EXPECT_FALSE(f.measured);
  EXPECT_TRUE(f.points.empty());
}

}  // namespace
}  // namespace loopsim::sweep
