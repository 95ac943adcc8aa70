// app/run_summary: summary.json <-> RunSummary — a filled summary survives the round trip with
// its key order, missing keys read as NaN / -1 / empty / absent, and a malformed file is named.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "app/run_summary.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

RunSummary filled() {
  RunSummary s;
  s.status = "failed";
  s.failure = "t = 0.5 s: position projection did not converge";
  s.interrupted_by = "SIGTERM";
  s.scene = "models/examples/pendulum.yaml";
  s.model = "models/examples/pendulum.urdf";
  s.method = "mlp";
  s.integrator = "dopri5";
  s.linear_solver = "dense";
  s.tolerance = 1e-6;
  s.step = 1e-3;
  s.projection_tolerance = 1e-10;
  s.overrides = std::vector<std::string>{"duration=0.5", "model_overrides.link.arm.com=[0.5, 0, 0]"};
  s.model_overrides.push_back({"model_overrides.link.arm.com", "[0.5, 0, 0]", "--set:0", {{"arm", {1.0, 0.0, 0.0}}}});
  s.model_overrides.push_back({"model_overrides.link.*.mass", "2", "scene.yaml:7", {{"arm", {1.5}}, {"tip", {0.25}}}});
  s.t_end = 0.5;
  s.duration = 2.0;
  RunStats& st = s.stats;
  st.wall_time_s = 0.25;
  st.cpu_time_s = 0.125;
  st.steps = 100;
  st.rejected_steps = 3;
  st.rhs_evaluations = 700;
  st.factorizations = 710;
  st.projection_iterations = 200;
  st.position_iterations = 120;
  st.velocity_iterations = 80;
  st.projections_at_floor = 2;
  st.singular_steps = 4;
  st.singular_passages = 1;
  st.max_singular_velocity_violation = 3e-9;
  st.jacobian_evaluations = 11;
  st.newton_iterations = 12;
  st.max_position_violation = 1e-12;
  st.max_velocity_violation = 2e-13;
  st.energy_tracked = true;
  st.energy_initial = -9.81;
  st.energy_final = -9.8099;
  st.max_energy_drift = 1e-4;
  s.mechanical_energy_initial = -9.81;
  s.mechanical_energy_final = -9.8099;
  s.ngc = 7;
  s.ncn = 6;
  s.dof = 1;
  InitialStateRecord i;
  i.chassis_com_height_m = 0.5;
  i.chassis_frame_height_m = 0.3;
  i.fz_fl_n = 4264;
  i.fz_fr_n = 4276;
  i.fz_rl_n = 4027;
  i.fz_rr_n = 4036;
  i.equilibrium = true;
  i.equilibrium_iterations = 4;
  i.equilibrium_force_residual_n = 1e-7;
  s.initial_state = i;
  StepResponseMetrics yaw;
  yaw.t50 = 1.0;
  yaw.steady_state = 12.5;
  yaw.response_time = 0.25;
  yaw.peak_value = 14.0;
  yaw.peak_time = 0.5;
  yaw.overshoot = 0.12;
  yaw.settled = true;
  StepResponseMetrics roll;  // NaN figures: written as null, read back as NaN
  roll.note = "the input has no step";
  s.iso7401 = std::vector<std::pair<std::string, StepResponseMetrics>>{{"yaw_rate_deg_s", yaw}, {"roll_deg", roll}};
  ReferenceErrorRecord re;
  re.error.max_abs = 6.4e-8;
  re.error.worst_column = "P1.x";
  re.error.worst_t = 1.17;
  re.error.source = "closed form";
  re.error.output = "points";
  re.error.rows = 1001;
  re.error.columns = 2;
  re.error.per_column = {{"P1.x", 6.4e-8, 1.17, 2.0}, {"P1.y", 5.4e-8, 0.24, 1.0}};
  re.file = "/models/pendulum_reference.csv";
  s.reference_error = re;
  return s;
}

std::vector<std::string> keys(const json& j) {
  std::vector<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.push_back(it.key());
  return k;
}

TEST(RunSummary, KeysInTheFilesOrder) {
  const json j = to_json(filled());
  const std::vector<std::string> expected = {
      "status", "failure", "interrupted_by", "scene", "model", "method", "integrator", "linear_solver", "tolerance", "step",
      "projection_tolerance", "overrides", "model_overrides", "t_end", "duration", "wall_time_s", "cpu_time_s", "steps",
      "rejected_steps", "rhs_evaluations", "factorizations", "projection_iterations", "position_iterations",
      "velocity_iterations", "projections_at_floor", "singular_steps", "singular_passages", "max_singular_velocity_violation",
      "jacobian_evaluations", "newton_iterations", "max_position_violation", "max_velocity_violation",
      "mechanical_energy_initial", "mechanical_energy_final", "energy_conserved_by_the_effects", "energy_initial",
      "energy_final", "max_energy_drift", "ngc", "ncn", "dof", "initial_state", "iso7401", "reference_error"};
  EXPECT_EQ(keys(j), expected);
  EXPECT_EQ(j["model_overrides"][0]["elements"][0]["file_value"], json::array({1.0, 0.0, 0.0}));
  EXPECT_EQ(j["model_overrides"][1]["elements"][1]["file_value"], json(0.25));  // one value: a number
  EXPECT_TRUE(j["iso7401"]["roll_deg"]["steady_state"].is_null());
  EXPECT_EQ(j["iso7401"]["roll_deg"]["note"], "the input has no step");
  EXPECT_FALSE(j["iso7401"]["yaw_rate_deg_s"].contains("note"));
  EXPECT_EQ(keys(j["initial_state"]).back(), "equilibrium_force_residual_n");
  EXPECT_EQ(keys(j["reference_error"]).back(), "file");
}

TEST(RunSummary, RoundTripKeepsEveryFieldAndTheText) {
  const RunSummary s = filled();
  const std::string text = run_summary_text(s);
  const RunSummary r = run_summary_from_json(json::parse(text));
  EXPECT_EQ(run_summary_text(r), text);
  EXPECT_EQ(r.status, s.status);
  EXPECT_EQ(r.failure, s.failure);
  EXPECT_FALSE(r.failure_key_last);
  EXPECT_EQ(r.interrupted_by, "SIGTERM");
  EXPECT_EQ(r.scene, s.scene);
  EXPECT_EQ(r.linear_solver, "dense");
  EXPECT_DOUBLE_EQ(r.tolerance, 1e-6);
  EXPECT_EQ(r.overrides, s.overrides);
  ASSERT_EQ(r.model_overrides.size(), 2u);
  EXPECT_EQ(r.model_overrides[1].given_at, "scene.yaml:7");
  EXPECT_EQ(r.model_overrides[1].elements[1].name, "tip");
  EXPECT_EQ(r.model_overrides[1].elements[1].file_value, std::vector<double>{0.25});
  EXPECT_EQ(r.stats.steps, 100);
  EXPECT_EQ(r.stats.singular_passages, 1);
  EXPECT_DOUBLE_EQ(r.stats.max_energy_drift, 1e-4);
  EXPECT_TRUE(r.stats.energy_tracked);
  EXPECT_EQ(r.dof, 1);
  ASSERT_TRUE(r.initial_state);
  EXPECT_TRUE(r.initial_state->equilibrium);
  EXPECT_EQ(r.initial_state->equilibrium_iterations, 4);
  EXPECT_DOUBLE_EQ(r.initial_state->fz_rr_n, 4036);
  ASSERT_TRUE(r.iso7401);
  ASSERT_EQ(r.iso7401->size(), 2u);
  EXPECT_EQ((*r.iso7401)[0].first, "yaw_rate_deg_s");
  EXPECT_DOUBLE_EQ((*r.iso7401)[0].second.overshoot, 0.12);
  EXPECT_TRUE(std::isnan((*r.iso7401)[1].second.steady_state));
  ASSERT_TRUE(r.reference_error);
  EXPECT_EQ(r.reference_error->error.rows, 1001u);
  ASSERT_EQ(r.reference_error->error.per_column.size(), 2u);
  EXPECT_DOUBLE_EQ(r.reference_error->error.per_column[1].worst_t, 0.24);
  EXPECT_EQ(r.reference_error->file, s.reference_error->file);
}

TEST(RunSummary, FailureLearnedLastStaysLast) {
  RunSummary s = filled();
  s.failure_key_last = true;  // only the plot failed, after the other keys
  const json j = to_json(s);
  EXPECT_EQ(keys(j).back(), "failure");
  EXPECT_EQ(keys(j)[1], "interrupted_by");
  const RunSummary r = run_summary_from_json(j);
  EXPECT_TRUE(r.failure_key_last);
  EXPECT_EQ(run_summary_text(r), run_summary_text(s));
}

TEST(RunSummary, ReferenceFailureIsTheOnlyKeyOfItsBlock) {
  RunSummary s = filled();
  s.reference_error = ReferenceErrorRecord{};
  s.reference_error->failure = "scene.yaml:15: error: cannot read the reference file";
  const json j = to_json(s);
  EXPECT_EQ(j["reference_error"], json({{"failure", s.reference_error->failure}}));
  EXPECT_EQ(run_summary_from_json(j).reference_error->failure, s.reference_error->failure);
}

TEST(RunSummary, RunningHasOnlyStatusScenePid) {
  RunSummary s;
  s.status = "running";
  s.scene = "a.yaml";
  s.pid = 42;
  EXPECT_EQ(run_summary_text(s), "{\n  \"status\": \"running\",\n  \"scene\": \"a.yaml\",\n  \"pid\": 42\n}\n");
  const RunSummary r = run_summary_from_json(to_json(s));
  EXPECT_EQ(r.pid, 42);
  EXPECT_FALSE(r.overrides);  // a running summary has none
  EXPECT_EQ(r.stats.steps, -1);
}

TEST(RunSummary, MissingKeysReadAsNaNMinusOneEmptyAbsent) {
  const RunSummary r = run_summary_from_json(json::parse(R"({"status": "ok", "tolerance": null, "steps": 12})"));
  EXPECT_EQ(r.status, "ok");
  EXPECT_EQ(r.failure, "");
  EXPECT_EQ(r.method, "");
  EXPECT_TRUE(std::isnan(r.tolerance));  // null
  EXPECT_TRUE(std::isnan(r.step));       // missing
  EXPECT_TRUE(std::isnan(r.stats.wall_time_s));
  EXPECT_TRUE(std::isnan(r.stats.max_position_violation));
  EXPECT_EQ(r.stats.steps, 12);
  EXPECT_EQ(r.stats.rhs_evaluations, -1);
  EXPECT_EQ(r.ngc, -1);
  EXPECT_EQ(r.pid, -1);
  EXPECT_FALSE(r.overrides);
  EXPECT_TRUE(r.model_overrides.empty());
  EXPECT_FALSE(r.initial_state);
  EXPECT_FALSE(r.iso7401);
  EXPECT_FALSE(r.reference_error);
  // Inside the blocks, too.
  const RunSummary b = run_summary_from_json(json::parse(R"({"iso7401": {"roll_deg": {"steady_state": 1.5}},
      "reference_error": {"per_column": [{"column": "x"}]}, "initial_state": {}})"));
  ASSERT_TRUE(b.iso7401);
  EXPECT_DOUBLE_EQ((*b.iso7401)[0].second.steady_state, 1.5);
  EXPECT_TRUE(std::isnan((*b.iso7401)[0].second.peak_value));
  ASSERT_TRUE(b.reference_error);
  EXPECT_TRUE(std::isnan(b.reference_error->error.max_abs));
  EXPECT_EQ(b.reference_error->error.source, "");
  ASSERT_EQ(b.reference_error->error.per_column.size(), 1u);
  EXPECT_TRUE(std::isnan(b.reference_error->error.per_column[0].max_abs));
  EXPECT_EQ(b.reference_error->error.per_column[0].reference_range, 0.0);
  ASSERT_TRUE(b.initial_state);
  EXPECT_FALSE(b.initial_state->equilibrium);
  EXPECT_TRUE(std::isnan(b.initial_state->chassis_com_height_m));
}

TEST(RunSummary, ReadsAFolderOrSaysThereIsNone) {
  const fs::path dir = test::fresh_dir("run_summary_read");
  fs::create_directories(dir);
  EXPECT_FALSE(read_run_summary(dir));  // no summary.json: not run yet
  std::ofstream(dir / "summary.json") << run_summary_text(filled());
  const auto s = read_run_summary(dir);
  ASSERT_TRUE(s);
  EXPECT_EQ(run_summary_text(*s), run_summary_text(filled()));
  fs::remove_all(dir);
}

TEST(RunSummary, MalformedFileNamesTheFileAndTheProblem) {
  const fs::path dir = test::fresh_dir("run_summary_bad");
  fs::create_directories(dir);
  const std::string file = (dir / "summary.json").string();
  std::ofstream(dir / "summary.json") << "{\"status\": \"ok\", \"steps\": ";  // cut short
  try {
    read_run_summary(dir);
    FAIL() << "no error";
  } catch (const RunSummaryError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(file + ":0: error: not a readable run summary: ", 0), 0u) << e.what();
    EXPECT_NE(e.detail().find("parse error"), std::string::npos) << e.detail();
  }
  std::ofstream(dir / "summary.json") << R"({"status": "ok", "method": 3})";  // valid JSON, not a summary
  try {
    read_run_summary(dir);
    FAIL() << "no error";
  } catch (const RunSummaryError& e) {
    EXPECT_EQ(std::string(e.what()), file + ":0: error: not a readable run summary: \"method\" is not a string");
  }
  std::ofstream(dir / "summary.json") << "[1, 2]";
  EXPECT_THROW(read_run_summary(dir), RunSummaryError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace loopsim
