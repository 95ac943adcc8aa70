// app/sweep_plan: the grid axes, their Cartesian product as runs on a real scene, and plan.json
// written and read back to the same plan (the one --collect and --resume work from).
#include <gtest/gtest.h>

#include <fstream>

#include "app/sweep_batch.hpp"
#include "app/sweep_plan.hpp"
#include "test_util.hpp"

namespace loopsim::sweep {
namespace {

namespace fs = std::filesystem;

const std::string kFourBar = std::string(LOOPSIM_MODELS_DIR) + "/examples/four_bar.yaml";

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("loopsim_test_sweep_plan_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(SweepGrid, ListOfValuesKeepsBracketedCommas) {
  const GridAxis a = parse_grid("gravity=[0,0,-9.81],[0,0,-1.62]");
  EXPECT_EQ(a.key, "gravity");
  EXPECT_EQ(a.values, (std::vector<std::string>{"[0,0,-9.81]", "[0,0,-1.62]"}));
  EXPECT_EQ(parse_grid("solver.method=mlp,lp").values, (std::vector<std::string>{"mlp", "lp"}));
}

TEST(SweepGrid, DecadeRangeRunsFromHighToLow) {
  EXPECT_EQ(parse_grid("solver.tolerance=1e-3:1e-6").values, (std::vector<std::string>{"1e-03", "1e-04", "1e-05", "1e-06"}));
  EXPECT_EQ(parse_grid("solver.step=2.5e-2:1e-4").values, (std::vector<std::string>{"2.5e-02", "2.5e-03", "2.5e-04"}));
}

TEST(SweepGrid, BadAxesAreBadInput) {
  EXPECT_THROW(parse_grid("solver.tolerance"), BadInput);
  EXPECT_THROW(parse_grid("solver.tolerance="), BadInput);
  EXPECT_THROW(parse_grid("solver.tolerance=1e-6:1e-3"), BadInput);  // HI < LO
  EXPECT_THROW(parse_grid("solver.tolerance=1e-3,fast"), BadInput);  // not a number
  EXPECT_THROW(parse_grid("solver.method=mlp,,lp"), BadInput);
}

TEST(SweepGrid, FixedStepMapping) {
  EXPECT_DOUBLE_EQ(mapped_step(0), 1e-2);
  EXPECT_DOUBLE_EQ(mapped_step(1), 5e-3);
  EXPECT_DOUBLE_EQ(mapped_step(2), 2e-3);
  EXPECT_DOUBLE_EQ(mapped_step(3), 1e-3);
}

TEST(SweepSample, LatinHypercubeHasOnePointPerStratum) {
  const std::vector<SampleRange> ranges = {{"a", 0.0, 1.0}, {"b", 10.0, 20.0}};
  const auto pts = sample_design(ranges, 5, "lhs", 7);
  ASSERT_EQ(pts.size(), 5u);
  for (size_t k = 0; k < ranges.size(); ++k) {
    std::vector<int> per_stratum(5, 0);
    for (const auto& p : pts) {
      const double u = (p[k] - ranges[k].lo) / (ranges[k].hi - ranges[k].lo);
      ASSERT_GE(u, 0.0);
      ASSERT_LT(u, 1.0);
      ++per_stratum[static_cast<int>(u * 5)];
    }
    EXPECT_EQ(per_stratum, (std::vector<int>(5, 1))) << "range " << ranges[k].key;
  }
  EXPECT_EQ(sample_design(ranges, 5, "lhs", 7), pts);  // the same seed, the same points
  EXPECT_NE(sample_design(ranges, 5, "lhs", 8), pts);
}

PlanRequest four_bar_request(const fs::path& out) {
  PlanRequest r;
  r.scene = kFourBar;
  r.executable = "/opt/loopsim/bin/loopsim";
  r.sets = {"duration=0.2"};
  r.grid = {"solver.method=mlp,lp", "solver.tolerance=1e-4,1e-6"};
  r.out = out.string();
  return r;
}

TEST(SweepPlan, CrossProductOfTheGrid) {
  const fs::path out = fresh_dir("product");
  const Plan p = make_plan(four_bar_request(out));
  EXPECT_EQ(p.base, out);
  EXPECT_EQ(p.columns, (std::vector<std::string>{"solver.method", "solver.tolerance"}));
  ASSERT_EQ(p.runs.size(), 4u);
  // The first axis slowest; the accuracy axis last, as the id says.
  const std::vector<std::string> ids = {"001_mlp_tol1e-4", "002_mlp_tol1e-6", "003_lp_tol1e-4", "004_lp_tol1e-6"};
  for (size_t i = 0; i < ids.size(); ++i) {
    EXPECT_EQ(p.runs[i].id, ids[i]);
    EXPECT_EQ(p.runs[i].dir, out / "runs" / ids[i]);
  }
  EXPECT_EQ(p.runs[2].settings, (std::vector<std::string>{"solver.method=lp", "solver.tolerance=1e-4"}));
  EXPECT_EQ(p.runs[2].values.at("solver.method"), "lp");
  EXPECT_EQ(p.runs[2].values.at("solver.tolerance"), "1e-4");
  // No reference block in four_bar.yaml: a reference run at tight settings, compared on points.csv.
  ASSERT_TRUE(p.reference_run.has_value());
  EXPECT_FALSE(p.scene_reference);
  EXPECT_EQ(p.reference_output, "points");
  EXPECT_EQ(p.reference_run->dir, out / "runs" / "reference");
  EXPECT_EQ(p.reference_run->settings.front(), "solver.integrator=dopri5");
  EXPECT_EQ(run_argv(p, p.runs[0]),
            (std::vector<std::string>{"/opt/loopsim/bin/loopsim", "run", p.scene, "--out", (out / "runs" / ids[0]).string(), "--quiet", "--set",
                                      "duration=0.2", "--set", "solver.method=mlp", "--set", "solver.tolerance=1e-4"}));
  fs::remove_all(out);
}

TEST(SweepPlan, FixedStepIntegratorsGetMappedSteps) {
  const fs::path out = fresh_dir("mapped");
  PlanRequest r = four_bar_request(out);
  r.grid = {"solver.integrator=dopri5,rk4", "solver.tolerance=1e-4,1e-6"};
  const Plan p = make_plan(r);
  EXPECT_EQ(p.columns, (std::vector<std::string>{"solver.integrator", "solver.tolerance", "solver.step"}));
  ASSERT_EQ(p.runs.size(), 4u);
  EXPECT_EQ(p.runs[2].id, "003_rk4_h0.01");
  EXPECT_EQ(p.runs[3].id, "004_rk4_h0.005");
  EXPECT_EQ(p.runs[3].values.at("solver.tolerance"), "");
  EXPECT_EQ(p.step_note, kStepMapping);
  fs::remove_all(out);
}

TEST(SweepPlan, BadValuesNameTheirGrid) {
  const fs::path out = fresh_dir("bad");
  PlanRequest r = four_bar_request(out);
  r.grid = {"solver.tolerence=1e-3,1e-4"};
  try {
    make_plan(r);
    FAIL() << "no BadInput";
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("solver.tolerence"), std::string::npos) << e.what();
  }
  r.grid = {"solver.method=mlp", "solver.method=lp"};
  EXPECT_THROW(make_plan(r), BadInput);
  fs::remove_all(out);
}

TEST(SweepPlan, PlanJsonRoundTrip) {
  const fs::path out = fresh_dir("roundtrip");
  const Plan p = make_plan(four_bar_request(out));
  write_plan_files(p, 3);
  ASSERT_TRUE(fs::exists(out / "plan.json"));
  ASSERT_TRUE(fs::exists(out / "jobs.txt"));
  ASSERT_TRUE(fs::exists(out / "sweep.sbatch"));
  const Plan q = plan_from_json(out / "plan.json");
  EXPECT_EQ(q.base, p.base);
  EXPECT_EQ(q.scene, p.scene);
  EXPECT_EQ(q.sets, p.sets);
  EXPECT_EQ(q.columns, p.columns);
  EXPECT_EQ(q.inputs, p.inputs);
  EXPECT_EQ(q.exe, p.exe);
  EXPECT_EQ(q.reference_description, p.reference_description);
  EXPECT_EQ(q.reference_output, p.reference_output);
  ASSERT_EQ(q.grid.size(), p.grid.size());
  for (size_t i = 0; i < p.grid.size(); ++i) EXPECT_EQ(q.grid[i].values, p.grid[i].values);
  ASSERT_EQ(q.runs.size(), p.runs.size());
  for (size_t i = 0; i < p.runs.size(); ++i) {
    EXPECT_EQ(q.runs[i].id, p.runs[i].id);
    EXPECT_EQ(q.runs[i].dir, p.runs[i].dir);
    EXPECT_EQ(q.runs[i].settings, p.runs[i].settings);
    EXPECT_EQ(q.runs[i].values, p.runs[i].values);
  }
  ASSERT_TRUE(q.reference_run.has_value());
  EXPECT_EQ(q.reference_run->settings, p.reference_run->settings);
  // Written again, the same runs (the reference run reads back with an empty value per column).
  EXPECT_EQ(plan_json(q)["runs"], plan_json(p)["runs"]);
  EXPECT_EQ(plan_json(q)["reference"]["run"]["command"], plan_json(p)["reference"]["run"]["command"]);
  EXPECT_EQ(plan_difference(q, p), "");
  // jobs.txt: the reference first, then one line per run, each its job_line.
  std::ifstream jobs(out / "jobs.txt");
  std::vector<std::string> lines;
  for (std::string l; std::getline(jobs, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], job_line(p, *p.reference_run));
  EXPECT_EQ(lines[4], job_line(p, p.runs[3]));
  // Another grid in the same folder is another plan.
  PlanRequest other = four_bar_request(out);
  other.grid = {"solver.method=mlp,lp", "solver.tolerance=1e-4,1e-7"};
  EXPECT_NE(plan_difference(q, make_plan(other)), "");
  fs::remove_all(out);
}

TEST(SweepPlan, ShellQuoting) {
  EXPECT_EQ(shell_quote("a b"), "'a b'");
  EXPECT_EQ(shell_quote("it's"), "'it'\\''s'");
  EXPECT_THROW(shell_quote("two\nlines"), BadInput);
}

}  // namespace
}  // namespace loopsim::sweep
