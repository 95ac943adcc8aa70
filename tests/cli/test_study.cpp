// Parameter studies end to end: model_overrides (scene block and --set), their one-line errors,
// sampling designs (--sample/--range/--design/--seed), the metric columns and the sensitivity
// summary of a tiny J-turn study, per-column errors (--error-columns), and --collect/--resume
// with missing runs.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "test_util.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;
using test::CliRun;
using test::run_cli;

std::string read(const fs::path& p) { return test::read_text(p); }

// Rows of a CSV loopsim writes (no quoted commas in the fields these tests read).
std::vector<std::map<std::string, std::string>> read_rows(const fs::path& p, std::vector<std::string>* header = nullptr) {
  std::ifstream in(p);
  std::string line;
  std::vector<std::string> h;
  std::vector<std::map<std::string, std::string>> rows;
  auto split = [](const std::string& l) {
    std::vector<std::string> f(1);
    bool q = false;
    for (char c : l) {
      if (c == '"') q = !q;
      else if (c == ',' && !q) f.emplace_back();
      else f.back() += c;
    }
    return f;
  };
  if (!std::getline(in, line)) return rows;
  h = split(line);
  while (std::getline(in, line)) {
    const auto f = split(line);
    std::map<std::string, std::string> r;
    for (size_t i = 0; i < h.size() && i < f.size(); ++i) r[h[i]] = f[i];
    rows.push_back(r);
  }
  if (header) *header = h;
  return rows;
}

double num(const std::string& s) { return s.empty() ? NAN : std::strtod(s.c_str(), nullptr); }

// The last row's value of a column.
double last(const fs::path& csv, const std::string& column) { return num(read_rows(csv).back().at(column)); }

// Bad input: exit 2, one line on stderr in the FILE:LINE: error: shape, nothing on stdout.
void expect_one_line_error(const CliRun& r, const std::string& prefix, const std::string& text) {
  EXPECT_EQ(r.status, 2) << r.err << r.out;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind(prefix, 0), 0u) << r.err;
  EXPECT_NE(r.err.find(text), std::string::npos) << r.err;
}

const std::string kPendulum = test::models("examples/pendulum.yaml");
const std::string kJturn = test::models("scenes/jturn.yaml");

TEST(ModelOverrides, SetChangesTheBuiltModelAndIsRecordedNotTheFile) {
  const fs::path base = test::fresh_dir("study_mo_base"), moved = test::fresh_dir("study_mo_com");
  const std::string urdf = read(test::models("examples/pendulum.urdf"));
  ASSERT_EQ(run_cli("run " + kPendulum + " --set duration=0.5 --quiet --out " + base.string()).status, 0);
  const CliRun r = run_cli("run " + kPendulum + " --set duration=0.5 --set 'model_overrides.link.arm.com=[0.5, 0, 0]' --quiet --out " + moved.string());
  ASSERT_EQ(r.status, 0) << r.err;
  // Released horizontal, the pendulum's angular acceleration is m g r / (m r^2 + I): with its
  // centre of mass at r = 0.5 m instead of 1 m it falls about twice as fast, so it has turned
  // further after 0.5 s (the difference is of order 0.1 rad, far above any solver tolerance).
  const double q_base = std::abs(last(base / "joints.csv", "pivot.q")), q_moved = std::abs(last(moved / "joints.csv", "pivot.q"));
  EXPECT_GT(q_moved, q_base + 0.05) << q_base << " " << q_moved;
  EXPECT_EQ(read(test::models("examples/pendulum.urdf")), urdf);  // the file on disk is untouched
  const auto j = nlohmann::json::parse(read(moved / "summary.json"));
  ASSERT_EQ(j["model_overrides"].size(), 1u) << j.dump();
  const auto& o = j["model_overrides"][0];
  EXPECT_EQ(o["key"], "model_overrides.link.arm.com");
  EXPECT_EQ(o["given_at"], "--set:0");
  ASSERT_EQ(o["elements"].size(), 1u);
  EXPECT_EQ(o["elements"][0]["name"], "arm");
  EXPECT_EQ(o["elements"][0]["file_value"], nlohmann::json::array({1.0, 0.0, 0.0}));
  EXPECT_NE(read(moved / "scene.yaml").find("model_overrides.link.arm.com = [0.5, 0, 0]"), std::string::npos) << read(moved / "scene.yaml");
  fs::remove_all(base);
  fs::remove_all(moved);
}

TEST(ModelOverrides, SceneBlockWithAGlobMatchesEveryNamedElement) {
  const fs::path dir = test::fresh_dir("study_mo_block");
  fs::create_directories(dir);
  const fs::path scene = dir / "jturn_soft.yaml";
  std::string text = read(kJturn);
  text.replace(text.find("model: ../vehicle/"), 18, "model: " + test::models("vehicle/"));
  text += "model_overrides:\n  spring_damper:\n    \"f?_strut\": {stiffness: 25000}\n  antiroll_bar.rear_arb.stiffness: 60000\n";
  std::ofstream(scene) << text;
  const CliRun r = run_cli("run " + scene.string() + " --set render.enabled=false --set duration=0.5 --quiet --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(read(dir / "out" / "summary.json"));
  ASSERT_EQ(j["model_overrides"].size(), 2u) << j.dump();
  std::set<std::string> names;
  for (const auto& e : j["model_overrides"][0]["elements"]) {
    names.insert(e["name"].get<std::string>());
    EXPECT_EQ(e["file_value"], 29770.0);
  }
  EXPECT_EQ(names, (std::set<std::string>{"fl_strut", "fr_strut"}));
  EXPECT_EQ(j["model_overrides"][1]["given_at"], scene.string() + ":" + std::to_string(std::count(text.begin(), text.end(), '\n')));
  fs::remove_all(dir);
}

// Every key that does not exist, every value that cannot be one: one line naming the key.
TEST(ModelOverrides, UnknownKeysAndBadValuesAreOneLineErrors) {
  struct Case {
    std::string set, text;
  };
  const std::vector<Case> cases = {
      {"model_overrides.link.nosuch.mass=2", "model_overrides.link.nosuch.mass: the model has no link 'nosuch' (it has: ground, arm)"},
      {"model_overrides.link.arm.mas=2", "unknown attribute 'mas' of link in 'model_overrides.link.arm.mas'"},
      {"model_overrides.spring.arm.stiffness=2", "unknown model element kind 'spring' in 'model_overrides.spring'"},
      {"model_overrides.link.arm=2", "'model_overrides.link.arm' needs an attribute"},
      {"model_overrides.link.arm.mass=heavy", "'model_overrides.link.arm.mass' must be a number, not 'heavy'"},
      {"model_overrides.link.arm.mass=-1", "model_overrides.link.arm.mass: mass must not be negative"},
      {"model_overrides.link.arm.com=1", "'model_overrides.link.arm.com' must be a list of 3 numbers"},
      {"model_overrides.joint.pivot.lower=0", "model_overrides.joint.pivot.lower: joint 'pivot' has no <limit> to change"},
      {"model_overrides.antiroll_bar.front.stiffness=1", "the model has no antiroll_bar 'front' (it has: none)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.set);
    expect_one_line_error(run_cli("run " + kPendulum + " --set '" + c.set + "' --out " + (test::fresh_dir("study_err")).string()), "--set:0: error: ",
                          c.text);
  }
  // A tyre's groups and their attributes come from the model.
  expect_one_line_error(run_cli("run " + kJturn + " --set model_overrides.tire.fl.vertical.stifness=1 --out " + test::fresh_dir("study_err").string()),
                        "--set:0: error: ", "tire 'fl' <vertical> has no attribute 'stifness' (it has: damping, stiffness)");
  expect_one_line_error(run_cli("run " + kJturn + " --set model_overrides.tire.fl.vertcal.stiffness=1 --out " + test::fresh_dir("study_err").string()),
                        "--set:0: error: ", "tire 'fl' has no <vertcal>");
  // In the scene file: at the key's line.
  const fs::path dir = test::fresh_dir("study_err_file");
  fs::create_directories(dir);
  std::ofstream(dir / "s.yaml") << "model: " << test::models("examples/pendulum.urdf") << "\nmodel_overrides:\n  link:\n    arm:\n      mass: 2\n      izzz: 1\n";
  expect_one_line_error(run_cli("run " + (dir / "s.yaml").string() + " --out " + (dir / "out").string()), (dir / "s.yaml").string() + ":6: error: ",
                        "unknown attribute 'izzz' of link in 'model_overrides.link.arm.izzz'");
  fs::remove_all(dir);
  fs::remove_all(test::fresh_dir("study_err"));
}

// --------------------------------------------------------------------------------------------
// Designs

nlohmann::json plan(const std::string& args, const std::string& name) {
  const fs::path dir = test::fresh_dir("study_plan_" + name);
  const CliRun r = run_cli("sweep " + kPendulum + " --plan-only --out " + dir.string() + " " + args);
  EXPECT_EQ(r.status, 0) << r.err;
  const auto j = r.status == 0 ? nlohmann::json::parse(read(dir / "plan.json")) : nlohmann::json();
  fs::remove_all(dir);
  return j;
}

const std::string kMass = "model_overrides.link.arm.mass", kIzz = "model_overrides.link.arm.izz";
const std::string kRanges = " --range " + kMass + "=1:3 --range " + kIzz + "=0.001:0.01";

std::vector<double> values_of(const nlohmann::json& plan, const std::string& key) {
  std::vector<double> v;
  for (const auto& r : plan["runs"]) v.push_back(num(r["values"][key].get<std::string>()));
  return v;
}

TEST(SweepDesign, LatinHypercubePutsOneRunInEachStratumOfEveryRange) {
  const int n = 8;
  const auto p = plan("--sample 8" + kRanges, "lhs");
  ASSERT_EQ(p["runs"].size(), 8u);
  EXPECT_EQ(p["reference"]["kind"], "none");  // a parameter study makes no reference run
  EXPECT_EQ(p["sample"]["design"], "lhs");
  for (const auto& [key, lo, hi] : {std::tuple{kMass, 1.0, 3.0}, std::tuple{kIzz, 0.001, 0.01}}) {
    std::set<int> strata;
    for (const double v : values_of(p, key)) {
      ASSERT_GE(v, lo);
      ASSERT_LE(v, hi);
      // (Values carry 6 significant digits; that rounding could move a value across a stratum
      // edge only if it lay within 5e-6 of one.)
      strata.insert(std::min(n - 1, static_cast<int>(std::floor((v - lo) / (hi - lo) * n))));
    }
    EXPECT_EQ(strata.size(), 8u) << key;
  }
  // Each run's settings are what its row shows.
  EXPECT_EQ(p["runs"][0]["settings"][0], kMass + "=" + p["runs"][0]["values"][kMass].get<std::string>());
}

TEST(SweepDesign, TheSeedMakesTheDesignRepeatable) {
  const auto a = plan("--sample 5 --seed 42" + kRanges, "seed_a"), b = plan("--sample 5 --seed 42" + kRanges, "seed_b"),
             c = plan("--sample 5 --seed 43" + kRanges, "seed_c");
  EXPECT_EQ(values_of(a, kMass), values_of(b, kMass));
  EXPECT_EQ(values_of(a, kIzz), values_of(b, kIzz));
  EXPECT_NE(values_of(a, kMass), values_of(c, kMass));
}

TEST(SweepDesign, UniformAndNormalStayInTheirRanges) {
  for (const char* design : {"uniform", "normal"}) {
    const auto p = plan(std::string("--sample 40 --design ") + design + kRanges, design);
    std::vector<double> m = values_of(p, kMass);
    ASSERT_EQ(m.size(), 40u);
    for (const double v : m) {
      EXPECT_GE(v, 1.0) << design;
      EXPECT_LE(v, 3.0) << design;
    }
    // The normal design's standard deviation is a quarter of the range (truncated at 2 sigma: 0.88
    // of it, 0.44): its sample deviation over 40 values lies well below the uniform's 0.577.
    double mean = 0, var = 0;
    for (const double v : m) mean += v / m.size();
    for (const double v : m) var += (v - mean) * (v - mean) / (m.size() - 1);
    if (std::string(design) == "normal") {
      EXPECT_LT(std::sqrt(var), 0.55);
    } else {
      EXPECT_GT(std::sqrt(var), 0.45);
    }
  }
}

TEST(SweepDesign, BadDesignInputIsOneLine) {
  const std::string out = " --plan-only --out " + test::fresh_dir("study_bad").string();
  expect_one_line_error(run_cli("sweep " + kPendulum + " --sample 4" + out), "loopsim sweep:0: error: ", "give the ranges to sample, --range KEY=LO:HI");
  expect_one_line_error(run_cli("sweep " + kPendulum + " --range " + kMass + "=1:3" + out), "loopsim sweep:0: error: ", "give the number of runs with --sample N");
  expect_one_line_error(run_cli("sweep " + kPendulum + " --sample 4 --range " + kMass + "=3:1" + out), "loopsim sweep:0: error: ", "needs LO < HI");
  expect_one_line_error(run_cli("sweep " + kPendulum + " --sample 4 --range " + kMass + "=1" + out), "loopsim sweep:0: error: ", "not of the form KEY=LO:HI");
  expect_one_line_error(run_cli("sweep " + kPendulum + " --sample 4 --design sobol --range " + kMass + "=1:3" + out), "loopsim sweep:0: error: ",
                        "--design 'sobol': unknown (known: lhs, uniform, normal)");
  // A name the model does not have is found when planning, not in every run.
  expect_one_line_error(run_cli("sweep " + kPendulum + " --sample 4 --range model_overrides.link.rod.mass=1:3" + out), "loopsim sweep:0: error: ",
                        "the model has no link 'rod'");
  expect_one_line_error(run_cli("sweep " + kPendulum + " --sample 4 --range model_overrides.link.arm.mas=1:3" + out), "loopsim sweep:0: error: ",
                        "unknown attribute 'mas'");
  fs::remove_all(test::fresh_dir("study_bad"));
}

// --------------------------------------------------------------------------------------------
// A tiny J-turn study: 3 Latin-hypercube runs over the rear anti-roll bar (0.4 s each; 3 is the
// fewest a one-input fit with a residual takes)

TEST(SweepStudy, JturnMetricsAndTheirSensitivity) {
  const fs::path dir = test::fresh_dir("study_jturn");
  const std::string urdf = read(test::models("vehicle/vehicle_18.urdf"));
  const CliRun r = run_cli("sweep " + kJturn + " --set render.enabled=false --set outputs.bodies=[] --sample 3 --seed 3 --range "
                           "model_overrides.antiroll_bar.rear_arb.stiffness=40000:80000 --jobs 2 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_EQ(read(test::models("vehicle/vehicle_18.urdf")), urdf);
  const auto rows = read_rows(dir / "sweep.csv");
  ASSERT_EQ(rows.size(), 3u);
  const std::string key = "model_overrides.antiroll_bar.rear_arb.stiffness", metric = "yaw_rate_deg_s.steady_state";
  std::vector<double> x, y;
  for (const auto& row : rows) {
    ASSERT_EQ(row.at("status"), "ok") << row.at("message");
    x.push_back(num(row.at(key)));
    y.push_back(num(row.at(metric)));
    EXPECT_GT(y.back(), 5.0);  // an 80 km/h J-turn at 45 deg of handwheel: about 15 deg/s
  }
  // sensitivity.csv's effect is the least-squares slope of the metric over the sampled range.
  const double lo = *std::min_element(x.begin(), x.end()), hi = *std::max_element(x.begin(), x.end());
  Eigen::MatrixXd X(3, 2);
  Eigen::VectorXd Y(3);
  for (int i = 0; i < 3; ++i) X(i, 0) = 1, X(i, 1) = (x[i] - lo) / (hi - lo), Y(i) = y[i];
  const double effect = X.colPivHouseholderQr().solve(Y)(1);
  bool found = false;
  for (const auto& s : read_rows(dir / "sensitivity.csv"))
    if (s.at("metric") == metric && s.at("input") == key) {
      found = true;
      // The CSV keeps 10 digits; the slope is recomputed here from sweep.csv's 10-digit values.
      EXPECT_NEAR(num(s.at("effect")), effect, 1e-6 * std::abs(effect));
    }
  EXPECT_TRUE(found);
  // More rear roll stiffness moves load transfer to the rear axle: less rear grip, more yaw (the
  // 32-run study in the README: +1.3 deg/s over 40 to 80 kN/m).
  EXPECT_GT(effect, 0.0);
  EXPECT_TRUE(fs::exists(dir / "sensitivity.png"));
  EXPECT_NE(r.out.find("Sensitivity"), std::string::npos);
  // Run folders collected without the plan: a study's runs have no reference, which is no error.
  std::string folders;
  for (const auto& row : rows) folders += " " + (dir / "runs" / row.at("id")).string();
  const CliRun c = run_cli("sweep --collect" + folders + " --out " + (dir / "again").string());
  ASSERT_EQ(c.status, 0) << c.err;
  const auto again = read_rows(dir / "again" / "sweep.csv");
  ASSERT_EQ(again.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(again[i].at("status"), "ok") << again[i].at("message");
    EXPECT_EQ(again[i].at(metric), rows[i].at(metric));
  }
  fs::remove_all(dir);
}

// --------------------------------------------------------------------------------------------
// Per-column errors, missing runs, --resume

const std::string kTwo = " --grid solver.tolerance=1e-4,1e-7 --set duration=0.3 --jobs 2";

TEST(SweepErrors, PerColumnErrorsAndTheOldFigureIsTheirLargest) {
  const fs::path dir = test::fresh_dir("study_cols");
  const std::string cols = "bob.x,bob.y,bob.z,bob.vx,bob.vy,bob.vz";
  const CliRun r = run_cli("sweep " + kPendulum + kTwo + " --error-columns " + cols + " --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.err;
  for (const auto& row : read_rows(dir / "sweep.csv")) {
    double largest = 0;
    for (const char* c : {"bob.x", "bob.y", "bob.z", "bob.vx", "bob.vy", "bob.vz"}) {
      const double e = num(row.at(std::string("error_") + c));
      ASSERT_TRUE(std::isfinite(e)) << c;
      largest = std::max(largest, e);
      // A column constant in the reference (the swing plane's normal) has no range: no relative error.
      const std::string rel = row.at(std::string("rel_error_") + c);
      if (!rel.empty()) {
        EXPECT_GE(num(rel), 0.0);
      }
    }
    // points.csv is the compared CSV and these are all its columns: the old figure is their max.
    EXPECT_EQ(largest, num(row.at("error"))) << row.at("id");
  }
  EXPECT_NE(r.out.find("bob.vx [m/s]"), std::string::npos) << r.out;
  // A column no run compared (points.csv's are known only after the runs): one line at collect.
  expect_one_line_error(run_cli("sweep --collect " + dir.string() + " --error-columns bob.x,bob.w"), "loopsim sweep:0: error: ",
                        "--error-columns: no run compared a column 'bob.w' (compared: bob.x, bob.y, bob.z, bob.vx, bob.vy, bob.vz)");
  fs::remove_all(dir);
}

TEST(SweepResume, CollectNamesMissingRunsAndResumeRunsOnlyThose) {
  const fs::path dir = test::fresh_dir("study_resume");
  ASSERT_EQ(run_cli("sweep " + kPendulum + kTwo + " --out " + dir.string()).status, 0);
  fs::path gone;
  for (const auto& e : fs::directory_iterator(dir / "runs"))
    if (e.path().filename().string().rfind("002", 0) == 0) gone = e.path();
  ASSERT_FALSE(gone.empty());
  fs::remove(gone / "summary.json");
  const CliRun c = run_cli("sweep --collect " + dir.string());
  EXPECT_EQ(c.status, 1) << c.err;  // a table with a hole is not a success
  EXPECT_NE(c.err.find("1 of 2 runs missing (" + gone.filename().string() + ")"), std::string::npos) << c.err;
  const std::string missing = read(dir / "missing.txt");
  EXPECT_EQ(std::count(missing.begin(), missing.end(), '\n'), 1) << missing;
  EXPECT_NE(missing.find(gone.filename().string()), std::string::npos);
  // Another plan in the folder is refused; the same one runs only the missing run.
  expect_one_line_error(run_cli("sweep " + kPendulum + " --grid solver.tolerance=1e-4,1e-8 --set duration=0.3 --resume --out " + dir.string()),
                        "loopsim sweep:0: error: --resume: ", "is another plan");
  const CliRun re = run_cli("sweep " + kPendulum + kTwo + " --resume --out " + dir.string());
  ASSERT_EQ(re.status, 0) << re.err;
  EXPECT_NE(re.err.find("resuming: 2 runs done, 1 to run"), std::string::npos) << re.err;  // the reference and 001
  for (const auto& row : read_rows(dir / "sweep.csv")) EXPECT_EQ(row.at("status"), "ok");
  EXPECT_FALSE(fs::exists(dir / "missing.txt"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace loopsim
