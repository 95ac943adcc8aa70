// `loopsim sweep` end to end: the in-process sweep (sweep.csv, the diagram, errors against a
// reference run), the plan for other machines (jobs.txt, sweep.sbatch, plan.json) run by GNU
// parallel and collected, bad --grid input, and the scene's reference block in `loopsim run`.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_util.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;

using test::CliRun;
using test::run_cli;

std::string read(const fs::path& p) { return test::read_text(p); }
fs::path fresh_dir(const std::string& name) { return test::fresh_dir("sweep_" + name); }

// A CSV with a header (fields in double quotes may hold commas): rows as column -> text.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> f(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        f.back() += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        f.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      f.emplace_back();
    } else {
      f.back() += c;
    }
  }
  return f;
}

Csv read_csv(const fs::path& p) {
  Csv c;
  std::ifstream in(p);
  std::string line;
  if (!std::getline(in, line)) return c;
  c.header = split_csv_line(line);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto f = split_csv_line(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < c.header.size() && i < f.size(); ++i) row[c.header[i]] = f[i];
    c.rows.push_back(std::move(row));
  }
  return c;
}

size_t count_lines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

double num(const std::string& s) { return s.empty() ? NAN : std::strtod(s.c_str(), nullptr); }

// 2 methods x 2 tolerances of the pendulum, 1 s: four runs of a few milliseconds, plus the
// reference run (dopri5 at 1e-12).
const std::string kGrid = " --grid solver.method=mlp,lp --grid solver.tolerance=1e-4,1e-8 --set duration=1 --jobs 2";

class Sweep : public ::testing::Test {
 protected:
  // The in-process sweep, shared by the tests that look at it.
  static void SetUpTestSuite() {
    dir_ = new fs::path(fresh_dir("inproc"));
    run_ = new CliRun(run_cli("sweep " + test::models("examples/pendulum.yaml") + kGrid + " --out " + dir_->string()));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete run_;
  }
  static fs::path* dir_;
  static CliRun* run_;
};
fs::path* Sweep::dir_ = nullptr;
CliRun* Sweep::run_ = nullptr;

TEST_F(Sweep, WritesOneRowPerRunAndTheDiagram) {
  ASSERT_EQ(run_->status, 0) << run_->err << run_->out;
  const Csv csv = read_csv(*dir_ / "sweep.csv");
  for (const char* h : {"id", "solver.method", "solver.tolerance", "status", "error", "error_source", "wall_time_s", "cpu_time_s", "steps",
                        "rhs_evaluations", "factorizations", "projection_iterations", "max_position_violation"})
    EXPECT_NE(std::find(csv.header.begin(), csv.header.end(), h), csv.header.end()) << h;
  ASSERT_EQ(csv.rows.size(), 4u);
  const std::vector<std::pair<std::string, std::string>> expected = {{"mlp", "1e-4"}, {"mlp", "1e-8"}, {"lp", "1e-4"}, {"lp", "1e-8"}};
  for (size_t i = 0; i < 4; ++i) {
    const auto& r = csv.rows[i];
    EXPECT_EQ(r.at("solver.method"), expected[i].first);
    EXPECT_EQ(r.at("solver.tolerance"), expected[i].second);
    EXPECT_EQ(r.at("status"), "ok") << r.at("message");
    EXPECT_GT(num(r.at("cpu_time_s")), 0.0);
    EXPECT_GT(num(r.at("steps")), 0.0);
    // Every run keeps its outputs.
    EXPECT_TRUE(fs::exists(*dir_ / "runs" / r.at("id") / "summary.json")) << r.at("id");
    EXPECT_TRUE(fs::exists(*dir_ / "runs" / r.at("id") / "points.csv")) << r.at("id");
  }
  const std::string png = read(*dir_ / "work_precision.png");
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_NE(run_->out.find("Pareto front"), std::string::npos) << run_->out;
  EXPECT_NE(run_->out.find("error <= 1e-01"), std::string::npos) << run_->out;
}

TEST_F(Sweep, WithoutAReferenceBlockMakesAndNamesAReferenceRun) {
  ASSERT_EQ(run_->status, 0) << run_->err;
  const Csv csv = read_csv(*dir_ / "sweep.csv");
  for (const auto& r : csv.rows) EXPECT_NE(r.at("error_source").find("reference run"), std::string::npos) << r.at("error_source");
  EXPECT_NE(run_->out.find("reference run made by the sweep"), std::string::npos) << run_->out;
  // min(1e-12, tightest tolerance 1e-8 / 1000) = 1e-12, dopri5.
  const auto ref = nlohmann::json::parse(read(*dir_ / "runs" / "reference" / "summary.json"));
  EXPECT_EQ(ref["status"], "ok");
  EXPECT_EQ(ref["integrator"], "dopri5");
  EXPECT_DOUBLE_EQ(ref["tolerance"].get<double>(), 1e-12);
  EXPECT_DOUBLE_EQ(ref["projection_tolerance"].get<double>(), 1e-12);
}

TEST_F(Sweep, ErrorsDecreaseWithTighterTolerance) {
  // dopri5's global error is proportional to its tolerance (the step control keeps the local
  // error per step below it; the README measures error ∝ tolerance), so four decades of
  // tolerance give errors about four decades apart, far above the reference run's own error
  // (tolerance 1e-12, four decades further down). A factor of 10 leaves three decades of margin.
  ASSERT_EQ(run_->status, 0) << run_->err;
  const Csv csv = read_csv(*dir_ / "sweep.csv");
  ASSERT_EQ(csv.rows.size(), 4u);
  for (size_t m = 0; m < 2; ++m) {
    const double loose = num(csv.rows[2 * m].at("error")), tight = num(csv.rows[2 * m + 1].at("error"));
    EXPECT_TRUE(std::isfinite(loose) && std::isfinite(tight)) << csv.rows[2 * m].at("id");
    EXPECT_GT(tight, 0.0);
    EXPECT_LT(tight, loose / 10) << csv.rows[2 * m].at("solver.method") << ": " << tight << " vs " << loose;
  }
}

TEST_F(Sweep, PlanRunByParallelAndCollectedGivesTheSameRows) {
  ASSERT_EQ(run_->status, 0) << run_->err;
  const fs::path dir = fresh_dir("plan");
  const CliRun plan = run_cli("sweep " + test::models("examples/pendulum.yaml") + kGrid + " --plan-only --out " + dir.string());
  ASSERT_EQ(plan.status, 0) << plan.err;
  // The reference run first, then the four runs; the array covers all five lines.
  const std::string jobs = read(dir / "jobs.txt");
  EXPECT_EQ(count_lines(jobs), 5u);
  EXPECT_NE(jobs.substr(0, jobs.find('\n')).find("runs/reference"), std::string::npos) << jobs;
  const std::string sbatch = read(dir / "sweep.sbatch");
  EXPECT_NE(sbatch.find("#SBATCH --array=1-5\n"), std::string::npos) << sbatch;
  EXPECT_NE(sbatch.find("SLURM_ARRAY_TASK_ID"), std::string::npos);
  const auto pj = nlohmann::json::parse(read(dir / "plan.json"));
  ASSERT_EQ(pj["runs"].size(), 4u);
  EXPECT_EQ(pj["reference"]["kind"], "run");
  EXPECT_FALSE(fs::exists(dir / "sweep.csv"));  // nothing ran

  if (std::system("command -v parallel >/dev/null 2>&1") != 0) {
    fs::remove_all(dir);
    GTEST_SKIP() << "GNU parallel is not installed (apt-get install parallel): the plan was checked, not run";
  }
  const int rc = std::system(("parallel --will-cite --jobs 2 < " + (dir / "jobs.txt").string() + " >/dev/null 2>&1").c_str());
  ASSERT_EQ(rc, 0) << "parallel failed on " << dir / "jobs.txt";
  const CliRun col = run_cli("sweep --collect " + dir.string());
  ASSERT_EQ(col.status, 0) << col.err;
  const Csv a = read_csv(*dir_ / "sweep.csv"), b = read_csv(dir / "sweep.csv");
  EXPECT_EQ(a.header, b.header);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (size_t i = 0; i < a.rows.size(); ++i) {
    for (const char* k : {"id", "solver.method", "solver.tolerance", "status", "error_source", "steps", "rhs_evaluations", "factorizations",
                          "projection_iterations"})
      EXPECT_EQ(a.rows[i].at(k), b.rows[i].at(k)) << k << " of " << a.rows[i].at("id");
    // Same settings, same process: runs are deterministic, so the errors agree to the digits kept.
    const double ea = num(a.rows[i].at("error")), eb = num(b.rows[i].at("error"));
    EXPECT_NEAR(ea, eb, 1e-9 * std::abs(ea)) << a.rows[i].at("id");
    EXPECT_EQ(a.rows[i].at("max_position_violation"), b.rows[i].at("max_position_violation"));
  }
  EXPECT_TRUE(fs::exists(dir / "work_precision.png"));
  fs::remove_all(dir);
}

TEST(SweepPlan, LogRangeAndTheStepsOfFixedStepIntegrators) {
  const fs::path dir = fresh_dir("range");
  const CliRun r = run_cli("sweep " + test::models("examples/pendulum.yaml") +
                           " --grid solver.integrator=dopri5,rk4 --grid solver.tolerance=1e-3:1e-10 --plan-only --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.err;
  // 1e-3:1e-10 is 8 decades; rk4 gets the 8 mapped steps; plus the reference run.
  EXPECT_EQ(count_lines(read(dir / "jobs.txt")), 2u * 8u + 1u);
  const auto pj = nlohmann::json::parse(read(dir / "plan.json"));
  ASSERT_EQ(pj["runs"].size(), 16u);
  EXPECT_EQ(pj["runs"][0]["values"]["solver.tolerance"], "1e-03");
  EXPECT_EQ(pj["runs"][7]["values"]["solver.tolerance"], "1e-10");
  const std::vector<std::string> steps = {"0.01", "0.005", "0.002", "0.001", "0.0005", "0.0002", "0.0001", "5e-05"};
  for (size_t k = 0; k < 8; ++k) {
    const auto& run = pj["runs"][8 + k];
    EXPECT_EQ(run["values"]["solver.step"], steps[k]);
    EXPECT_EQ(run["values"]["solver.tolerance"], "");  // rk4 does not use it
    for (const auto& s : run["settings"]) EXPECT_EQ(s.get<std::string>().find("solver.tolerance"), std::string::npos);
  }
  // The reference is 1000 x below the tightest tolerance, but not below 1e-13.
  bool found = false;
  for (const auto& s : pj["reference"]["run"]["settings"]) found = found || s == "solver.tolerance=1e-13";
  EXPECT_TRUE(found) << pj["reference"].dump();
  EXPECT_NE(r.out.find("1e-2, 5e-3, 2e-3"), std::string::npos) << r.out;  // the mapping is stated
  fs::remove_all(dir);
}

TEST(SweepPlan, BadGridIsExitTwoWithOneLine) {
  const fs::path dir = fresh_dir("bad");
  for (const std::string grid : {"solver.tolerence=1e-3,1e-4", "solver.tolerance=1e-3:abc", "solver.tolerance=1e-6:1e-3",
                                 "solver.integrator=dopri5,rk5", "solver.tolerance"}) {
    const CliRun r = run_cli("sweep " + test::models("examples/pendulum.yaml") + " --grid " + grid + " --out " + dir.string());
    EXPECT_EQ(r.status, 2) << grid;
    EXPECT_EQ(count_lines(r.err), 1u) << grid << ": " << r.err;
    EXPECT_NE(r.err.find("error: "), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(fs::exists(dir / "runs")) << grid;
  }
  const CliRun unknown = run_cli("sweep " + test::models("examples/pendulum.yaml") + " --grid solver.tolerence=1e-3,1e-4");
  EXPECT_NE(unknown.err.find("solver.tolerence"), std::string::npos) << unknown.err;
  fs::remove_all(dir);
}

TEST(SweepPlan, EveryRunFailingIsExitOne) {
  // A crank torque that jumps to 1e200 N·m at t = 0.05 s fails every run; the reference run is
  // made without it and succeeds.
  const fs::path dir = fresh_dir("allfail");
  const CliRun r = run_cli("sweep " + test::models("examples/four_bar.yaml") +
                           " --grid solver.method=mlp,lp --set duration=0.1"
                           " --set 'loads=[{joint: crank_pivot, table: [[0, 0], [0.05, 0], [0.06, 1e200]]}]' --reference-set 'loads=[]'"
                           " --out " + dir.string());
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("every run failed"), std::string::npos) << r.err;
  const Csv csv = read_csv(dir / "sweep.csv");
  ASSERT_EQ(csv.rows.size(), 2u);
  for (const auto& row : csv.rows) {
    EXPECT_EQ(row.at("status"), "failed");
    EXPECT_FALSE(row.at("message").empty());
  }
  fs::remove_all(dir);
}

// The pendulum released horizontal: the bob starts exactly at (1, 0, 0). The reference says
// x = 1.25 at t = 0, so the error is 0.25 there (and the bob only moves inward afterwards).
std::string scene_with_reference(const fs::path& dir, const std::string& reference) {
  fs::create_directories(dir);
  const fs::path scene = dir / "ref.yaml";
  std::ofstream(scene) << "model: " << test::models("examples/pendulum.urdf") << "\n"
                       << "duration: 0.5\neffects: [gravity]\n"
                       << "solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-8, projection_tolerance: 1.0e-12}\n"
                       << "outputs:\n  every: 0.01\n  points:\n    bob: {link: arm, xyz: [1, 0, 0]}\n"
                       << "reference: " << reference << "\n";
  return scene.string();
}

TEST(RunReference, InlineValuesGiveReferenceErrorInTheSummary) {
  const fs::path dir = fresh_dir("inline");
  const std::string scene = scene_with_reference(
      dir, "{output: points, columns: [bob.x, bob.z], values: [[0, 1.25, 0.0], [0.005, 1.0, -0.0001]], source: offset start}");
  const CliRun r = run_cli("run " + scene + " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(read(dir / "out" / "summary.json"));
  ASSERT_TRUE(j.contains("reference_error")) << j.dump(2);
  const auto& e = j["reference_error"];
  EXPECT_NEAR(e["max_abs"].get<double>(), 0.25, 1e-9);
  EXPECT_EQ(e["worst_column"], "bob.x");
  EXPECT_DOUBLE_EQ(e["worst_t"].get<double>(), 0.0);
  EXPECT_EQ(e["source"], "offset start");
  EXPECT_NE(r.out.find("reference: max abs error 0.25"), std::string::npos) << r.out;

  // A sweep of that scene takes its errors from the reference block and makes no reference run.
  const CliRun s = run_cli("sweep " + scene + " --grid solver.tolerance=1e-4,1e-6 --jobs 2 --out " + (dir / "sweep").string());
  ASSERT_EQ(s.status, 0) << s.err;
  const Csv csv = read_csv(dir / "sweep" / "sweep.csv");
  ASSERT_EQ(csv.rows.size(), 2u);
  for (const auto& row : csv.rows) {
    EXPECT_NE(row.at("error_source").find("scene reference: offset start"), std::string::npos) << row.at("error_source");
    EXPECT_NEAR(num(row.at("error")), 0.25, 1e-6);
  }
  EXPECT_FALSE(fs::exists(dir / "sweep" / "runs" / "reference"));
  fs::remove_all(dir);
}

TEST(RunReference, BadReferenceIsExitTwoNamingTheColumnOrTime) {
  const fs::path dir = fresh_dir("badref");
  const std::string missing = scene_with_reference(dir / "a", "{output: points, columns: [bob.w], values: [[0, 1]]}");
  // Without --quiet too: exit 2 prints nothing on stdout, and the one line names the scene's
  // reference line (what has to change), the CSV in parentheses.
  const CliRun a = run_cli("run " + missing + " --out " + (dir / "a" / "out").string());
  EXPECT_EQ(a.status, 2);
  EXPECT_EQ(count_lines(a.err), 1u) << a.err;
  EXPECT_EQ(a.out, "");
  EXPECT_EQ(a.err.rfind(missing + ":9: error: no column 'bob.w'", 0), 0u) << a.err;
  EXPECT_NE(a.err.find("points.csv:1)"), std::string::npos) << a.err;
  const auto j = nlohmann::json::parse(read(dir / "a" / "out" / "summary.json"));
  EXPECT_EQ(j["status"], "ok");  // the simulation itself succeeded
  EXPECT_TRUE(j["reference_error"].contains("failure"));

  const std::string late = scene_with_reference(dir / "b", "{output: points, columns: [bob.x], values: [[0, 1], [2.0, 0]]}");
  const CliRun b = run_cli("run " + late + " --quiet --out " + (dir / "b" / "out").string());
  EXPECT_EQ(b.status, 2);
  EXPECT_NE(b.err.find("reference time t = 2 s is outside the run's rows"), std::string::npos) << b.err;

  // A reference CSV file (relative to the scene) without the column.
  fs::create_directories(dir / "c");
  std::ofstream(dir / "c" / "ref.csv") << "t,bob.x\n0,1\n";
  const std::string file = scene_with_reference(dir / "c", "{output: points, columns: [bob.z], file: ref.csv}");
  const CliRun c = run_cli("run " + file + " --quiet --out " + (dir / "c" / "out").string());
  EXPECT_EQ(c.status, 2);
  EXPECT_NE(c.err.find(":9: error: no column 'bob.z'"), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("ref.csv:1)"), std::string::npos) << c.err;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace loopsim
