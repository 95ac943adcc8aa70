// app/run_scene called directly (no CLI process): a small scene run into a temp folder, its files
// and summary; bad input; a stop request; the reference comparison; a vehicle whose plot is lost.
#include <gtest/gtest.h>

#include <csignal>
#include <fstream>

#include "app/run_scene.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;

TEST(RunScene, PendulumWritesItsOutputsAndSummary) {
  const fs::path dir = test::fresh_dir("run_scene_pendulum");
  RunRequest req;
  req.scene = test::models("examples/pendulum.yaml");
  req.sets = {"duration=0.2"};
  req.out = dir.string();
  int claimed = 0;
  req.on_folder_claimed = [&] {
    ++claimed;
    EXPECT_EQ(read_run_summary(dir)->status, "running");  // the folder says a run is on
  };
  const RunOutcome r = run_scene(req);
  EXPECT_EQ(r.exit, RunExit::Ok) << r.error;
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(claimed, 1);
  EXPECT_TRUE(r.simulated);
  EXPECT_EQ(r.dir, dir);
  for (const char* f : {"summary.json", "scene.yaml", "bodies.csv", "joints.csv", "points.csv"}) EXPECT_TRUE(fs::exists(dir / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "channels.csv"));
  EXPECT_EQ(r.report.rfind("loopsim run " + req.scene + ": finished at t = 0.2 s of 0.2 s (mlp, dopri5", 0), 0u) << r.report;
  EXPECT_NE(r.report.find("  outputs in " + dir.string() + "/\n"), std::string::npos) << r.report;

  ASSERT_TRUE(r.summary);
  const RunSummary& s = *r.summary;
  EXPECT_EQ(s.status, "ok");
  EXPECT_EQ(s.scene, req.scene);
  EXPECT_EQ(s.method, "mlp");
  EXPECT_EQ(s.integrator, "dopri5");
  EXPECT_DOUBLE_EQ(s.tolerance, 1e-10);
  EXPECT_DOUBLE_EQ(s.t_end, 0.2);
  EXPECT_DOUBLE_EQ(s.duration, 0.2);
  EXPECT_EQ(s.overrides, std::vector<std::string>{"duration=0.2"});
  EXPECT_EQ(s.dof, 1);
  EXPECT_GT(s.stats.steps, 0);
  EXPECT_TRUE(s.stats.energy_tracked);  // gravity only: conservative
  EXPECT_NEAR(s.stats.energy_final, s.stats.energy_initial, 1e-6);
  EXPECT_FALSE(s.initial_state);  // not a vehicle
  EXPECT_FALSE(s.reference_error);
  // The file is the returned summary, through the one mapping.
  const auto on_disk = read_run_summary(dir);
  ASSERT_TRUE(on_disk);
  EXPECT_EQ(run_summary_text(*on_disk), run_summary_text(s));
  EXPECT_EQ(test::read_text(dir / "summary.json"), run_summary_text(s));
  fs::remove_all(dir);
}

TEST(RunScene, BadSceneIsBadInputAndWritesNothing) {
  const fs::path dir = test::fresh_dir("run_scene_bad");
  RunRequest req;
  req.scene = test::models("examples/pendulum.yaml");
  req.sets = {"solver.bogus=1"};
  req.out = dir.string();
  const RunOutcome r = run_scene(req);
  EXPECT_EQ(r.exit, RunExit::BadInput);
  EXPECT_EQ(r.error.rfind("--set:0: error: unknown key 'solver.bogus'", 0), 0u) << r.error;
  EXPECT_FALSE(r.summary);
  EXPECT_FALSE(r.simulated);
  EXPECT_EQ(r.report, "");
  EXPECT_FALSE(fs::exists(dir));
}

TEST(RunScene, StopFlagEndsTheRunAsInterrupted) {
  const fs::path dir = test::fresh_dir("run_scene_stop");
  volatile std::sig_atomic_t stop = SIGTERM;  // raised before the first step
  RunRequest req;
  req.scene = test::models("examples/pendulum.yaml");
  req.out = dir.string();
  req.stop = &stop;
  const RunOutcome r = run_scene(req);
  EXPECT_EQ(r.exit, RunExit::Interrupted);
  EXPECT_EQ(r.stop_signal, SIGTERM);
  EXPECT_NE(r.error.find(": error: interrupted by SIGTERM at t = 0 s of 10 s"), std::string::npos) << r.error;
  ASSERT_TRUE(r.summary);
  EXPECT_EQ(r.summary->status, "interrupted");
  EXPECT_EQ(r.summary->interrupted_by, "SIGTERM");
  EXPECT_EQ(read_run_summary(dir)->status, "interrupted");
  fs::remove_all(dir);
}

TEST(RunScene, ReferenceErrorIsInTheSummary) {
  const fs::path dir = test::fresh_dir("run_scene_reference");
  RunRequest req;
  req.scene = test::models("benchmarks/pendulum.yaml");  // closed-form reference over 10 s
  req.out = dir.string();
  const RunOutcome r = run_scene(req);
  ASSERT_EQ(r.exit, RunExit::Ok) << r.error;
  ASSERT_TRUE(r.summary && r.summary->reference_error);
  const ReferenceErrorRecord& e = *r.summary->reference_error;
  EXPECT_EQ(e.failure, "");
  EXPECT_EQ(e.error.output, "points");
  EXPECT_EQ(e.error.columns, 2u);
  EXPECT_LT(e.error.max_abs, 1e-6);
  EXPECT_NE(r.report.find("  reference: max abs error "), std::string::npos) << r.report;
  EXPECT_EQ(read_run_summary(dir)->reference_error->error.worst_column, e.error.worst_column);
  fs::remove_all(dir);
}

TEST(RunScene, VehicleFiguresAndALostPlot) {
  const fs::path dir = test::fresh_dir("run_scene_plot");
  fs::create_directories(dir);
  std::ofstream(dir / "plots") << "";  // a file where the plot's folder goes
  RunRequest req;
  req.scene = test::models("scenes/jturn.yaml");
  req.sets = {"duration=0.3", "render.enabled=false"};
  req.out = dir.string();
  const RunOutcome r = run_scene(req);
  EXPECT_EQ(r.exit, RunExit::Failed);
  EXPECT_NE(r.error.find(": error: outputs lost: the plot was not written: "), std::string::npos) << r.error;
  EXPECT_NE(r.report.find("  plot not written: "), std::string::npos) << r.report;
  ASSERT_TRUE(r.summary);
  const RunSummary& s = *r.summary;
  EXPECT_EQ(s.status, "failed");
  ASSERT_TRUE(s.initial_state);
  EXPECT_TRUE(s.initial_state->equilibrium);
  EXPECT_GT(s.initial_state->fz_fl_n, 1000);
  ASSERT_TRUE(s.iso7401);
  EXPECT_EQ(s.iso7401->size(), 4u);
  // Learned after the rest of the summary, the failure is its last key, as the file has had it.
  EXPECT_TRUE(s.failure_key_last);
  const std::string text = test::read_text(dir / "summary.json");
  EXPECT_EQ(text, run_summary_text(s));
  EXPECT_NE(text.find("\n  \"failure\": \"the plot was not written: "), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 4), "\"\n}\n");  // the failure string closes the file
  fs::remove_all(dir);
}

}  // namespace
}  // namespace loopsim
