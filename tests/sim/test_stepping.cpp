// The stepping API (Simulation::start / step / advance_to / finish, inputs between steps) held to
// run() and to closed-form motions: a rotor under a constant and a switched torque, a pendulum
// held by a PD loop at the angle where its torque balances gravity, a driven joint following its
// input, the pivot reaction of a hanging pendulum from the multipliers.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "loopsim/loopsim.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

struct Recorder : OutputSink {
  std::vector<double> t;
  std::vector<VecX> q;
  void sample(double tt, const VecX& qq, const VecX&, const VecX&) override {
    t.push_back(tt);
    q.push_back(qq);
  }
};

Scene scene_for(const std::string& model, double duration, std::vector<std::string> effects = {"gravity"}) {
  Scene s;
  s.file = "test.yaml";
  s.name = "test";
  s.model = model;
  s.duration = duration;
  s.effects = effects;
  s.outputs.every = 0.05;
  s.solver.tolerance = 1e-10;
  s.solver.projection_tolerance = 1e-12;
  return s;
}

Model load(const std::string& path) {
  Diagnostics d;
  return load_model(path, {}, d);
}

// run() is start, step until the end, finish: the same samples bit for bit.
TEST(Stepping, StepUntilTheEndIsRun) {
  const auto loaded = load_scene(test::models("examples/four_bar.yaml"));
  Scene scene = loaded->scene;
  scene.duration = 1.0;
  Simulation a(loaded->model, scene), b(loaded->model, scene);
  State sa = a.initial_state();
  Recorder ra, rb;
  const RunResult run = a.run(sa, {&ra});
  ASSERT_TRUE(run.ok) << run.failure;
  b.start(b.initial_state(), {&rb});
  long steps = 0;
  while (b.step()) ++steps;
  const RunResult stepped = b.finish();
  ASSERT_TRUE(stepped.ok) << stepped.failure;
  EXPECT_EQ(steps, run.stats.steps);
  EXPECT_EQ(stepped.stats.steps, run.stats.steps);
  EXPECT_EQ(b.time(), 1.0);
  ASSERT_EQ(ra.t.size(), rb.t.size());
  for (size_t k = 0; k < ra.t.size(); ++k) {
    EXPECT_EQ(ra.t[k], rb.t[k]);
    EXPECT_EQ(ra.q[k], rb.q[k]) << "sample " << k;
  }
  EXPECT_EQ(sa.q, b.state().q);
  EXPECT_FALSE(b.step()) << "a step past the end time";
}

// advance_to lands exactly on its time, and a run advanced in pieces ends where one run does,
// to the integrators' accuracy: dopri5 at rtol = atol = 1e-10 on the pendulum released
// horizontal; cutting steps at 0.37, 1.1 and 1.5 s changes the step sequence, so the two
// trajectories differ by the global errors of the two, each bounded by the tolerance times the
// growth over 2 s (≈ 1e-10·10): the bound 1e-9 rad; measured 2e-13. A wrong landing (a step of
// ~10⁻² s at ~3 rad/s) would be off by 10⁻².
TEST(Stepping, AdvanceToLandsOnItsTimeAndContinues) {
  const Model model = load(test::models("examples/pendulum.urdf"));
  const Scene scene = scene_for(model.file, 2.0);
  Simulation whole(model, scene), pieces(model, scene);
  State s = whole.initial_state();
  ASSERT_TRUE(whole.run(s, {}).ok);
  pieces.start(pieces.initial_state());
  for (double t : {0.37, 1.1, 1.5, 2.0}) {
    ASSERT_TRUE(pieces.advance_to(t)) << pieces.result().failure;
    EXPECT_EQ(pieces.time(), t);
  }
  ASSERT_TRUE(pieces.finish().ok);
  Simulation probe(model, scene);
  probe.start(s);
  const double end_whole = probe.joint_position("pivot");
  EXPECT_NEAR(pieces.joint_position("pivot"), end_whole, 1e-9);
  // Past the end time: the end time moves.
  Simulation more(model, scene);
  more.start(more.initial_state());
  ASSERT_TRUE(more.advance_to(2.5));
  EXPECT_EQ(more.time(), 2.5);
  EXPECT_EQ(more.end_time(), 2.5);
  EXPECT_THROW(more.advance_to(1.0), std::invalid_argument);
}

// A rotor about the world z axis (gravity along −z exerts no moment about it), J = 0.2 kg·m² about
// the axis. A torque τ set before the start, then −τ from t = 0.5 s:
//   θ(t) = τ t² / 2J on [0, 0.5],  θ(1) = θ(0.5) + ω(0.5)·0.5 − τ·0.5² / 2J = 2·θ(0.5),  ω(1) = 0.
// dopri5 integrates a quadratic exactly; the projection tolerance is 1e-12 and the restart at
// the switch makes it exact there too, so 1e-9 rad is rounding plus the tolerances.
TEST(Stepping, JointEffortSetBetweenStepsActsFromThere) {
  const Model model = test::build(test::robot(R"(
  <link name="base"/>
  <link name="rotor"><inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.2"/></inertial></link>
  <joint name="spin" type="continuous"><parent link="base"/><child link="rotor"/><axis xyz="0 0 1"/></joint>
)"));
  Scene scene = scene_for(model.file, 1.0);
  Simulation sim(model, scene);
  const double tau = 0.3, J = 0.2;
  sim.set_joint_effort("spin", tau);
  sim.start(sim.initial_state());
  ASSERT_TRUE(sim.advance_to(0.5));
  EXPECT_NEAR(sim.joint_position("spin"), tau * 0.25 / (2 * J), 1e-9);
  EXPECT_NEAR(sim.joint_velocity("spin"), tau * 0.5 / J, 1e-9);
  sim.set_joint_effort("spin", -tau);
  ASSERT_TRUE(sim.advance_to(1.0));
  EXPECT_NEAR(sim.joint_position("spin"), 2.0 * tau * 0.25 / (2 * J), 1e-9);
  EXPECT_NEAR(sim.joint_velocity("spin"), 0.0, 1e-9);
  EXPECT_NEAR(sim.accelerations()(6 * 0 + 5), -tau / J, 1e-9) << "ω̇' about the body z axis";
  const RunResult r = sim.finish();
  EXPECT_FALSE(r.stats.energy_tracked) << "a load does work: energy is not a conserved figure";
  EXPECT_THROW(sim.set_joint_effort("nowhere", 1.0), std::invalid_argument);
}

// The pendulum (1 kg at 1 m, axis +y, horizontal at θ = 0; gravity's moment about +y is
// m g cos θ) under u = kp (θ* − θ) − kd θ̇, sampled and held at 1 kHz, settles where
// kp (θ* − θ) + m g cos θ = 0 (solved here by Newton). kd gives damping ratio ≈ 0.7, so after
// 8 s the transient is e^{−ζ ω_n t} ≈ 1e-17 of its size; at rest the hold changes nothing (the
// fixed point of the sampled loop is the continuous one), so 1e-8 rad is the integrator's accuracy.
TEST(Stepping, PdLoopThroughStepSettlesWhereItsTorqueBalancesGravity) {
  const Model model = load(test::models("examples/pendulum.urdf"));
  const Scene scene = scene_for(model.file, 8.0);
  Simulation sim(model, scene);
  const double kp = 50.0, kd = 10.0, target = 0.0, mg = 9.81;
  sim.start(sim.initial_state());
  // The controller at 1 kHz: the effort is set, then held for 1 ms.
  for (int k = 1; k <= 8000; ++k) {
    sim.set_joint_effort("pivot", kp * (target - sim.joint_position("pivot")) - kd * sim.joint_velocity("pivot"));
    ASSERT_TRUE(sim.advance_to(k * 1e-3)) << sim.result().failure;
  }
  ASSERT_TRUE(sim.finish().ok);
  double theta = 0.0;
  for (int k = 0; k < 30; ++k) theta -= (kp * (target - theta) + mg * std::cos(theta)) / (-kp - mg * std::sin(theta));
  EXPECT_GT(theta, 0.15);
  EXPECT_NEAR(sim.joint_position("pivot"), theta, 1e-8);
}

// A <driver> given its motion between steps: the joint follows value + rate (t − t_set) to the
// projection tolerance (1e-12 on π).
TEST(Stepping, DriverSetBetweenStepsIsFollowed) {
  const Model model = test::build(test::robot(R"(
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="turn" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
  <driver name="motor" joint="turn"/>
)"));
  const Scene scene = scene_for(model.file, 1.0);
  Simulation sim(model, scene);
  sim.start(sim.initial_state());
  ASSERT_TRUE(sim.advance_to(0.2));
  EXPECT_NEAR(sim.joint_position("turn"), 0.0, 1e-12) << "held at zero by the scene";
  sim.set_driver("motor", 0.0, 2.0);
  ASSERT_TRUE(sim.advance_to(0.7));
  EXPECT_NEAR(sim.joint_position("turn"), 1.0, 1e-10);
  EXPECT_NEAR(sim.joint_velocity("turn"), 2.0, 1e-10);
  EXPECT_THROW(sim.set_driver("none", 0.0), std::invalid_argument);
}

// The pendulum hanging at rest (θ = π/2): Eq. 23's multipliers give the pivot's reaction on the
// arm, m g upward, and zero accelerations.
TEST(Stepping, MultipliersGiveTheHangingPendulumsPivotReaction) {
  const Model model = load(test::models("examples/pendulum.urdf"));
  Scene scene = scene_for(model.file, 0.1);
  scene.initial["pivot"].position = M_PI / 2;
  Simulation sim(model, scene);
  sim.start(sim.initial_state());
  EXPECT_LT(sim.accelerations().cwiseAbs().maxCoeff(), 1e-10);
  const JointReaction r = joint_reaction(model, model.find_joint("pivot"), sim.state().q, sim.multipliers());
  EXPECT_NEAR(r.force.z(), 9.81, 1e-9);
  EXPECT_NEAR(r.force.head<2>().norm(), 0.0, 1e-9);
  const Transform X = sim.link_pose("arm");
  EXPECT_NEAR((X * Vec3(1, 0, 0)).z(), -1.0, 1e-12) << "the bob below the pivot";
}

TEST(Stepping, ReadingsBeforeStartSayWhy) {
  const Model model = load(test::models("examples/pendulum.urdf"));
  const Scene scene = scene_for(model.file, 1.0);
  Simulation sim(model, scene);
  EXPECT_THROW(sim.step(), std::logic_error);
  EXPECT_THROW(sim.state(), std::logic_error);
}

// A state that cannot start a run is refused at start(), not found at the first step; times that
// are not finite are refused by advance_to and set_end_time.
TEST(Stepping, BadStatesAndTimesAreRefusedWhereTheyAreGiven) {
  const Model model = load(test::models("examples/pendulum.urdf"));
  const Scene scene = scene_for(model.file, 1.0);
  Simulation sim(model, scene);
  State good = sim.initial_state();
  State nan = good, short_q = good;
  nan.v(2) = std::numeric_limits<double>::quiet_NaN();
  short_q.q.conservativeResize(3);
  EXPECT_THROW(sim.start(nan), std::invalid_argument);
  EXPECT_THROW(sim.start(short_q), std::invalid_argument);
  sim.start(good);
  EXPECT_THROW(sim.advance_to(std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_THROW(sim.advance_to(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(sim.set_end_time(-1.0), std::invalid_argument);
}

// A second start() keeps the state's storage: a reference taken into state() before it still
// reads the new run's state (the Python module hands out numpy views of it).
TEST(Stepping, AStateReferenceStaysValidAcrossRuns) {
  const Model model = load(test::models("examples/pendulum.urdf"));
  const Scene scene = scene_for(model.file, 1.0);
  Simulation sim(model, scene);
  sim.start(sim.initial_state());
  const double* q = sim.state().q.data();
  ASSERT_TRUE(sim.advance_to(0.3));
  sim.start(sim.initial_state());
  ASSERT_TRUE(sim.advance_to(0.5));
  EXPECT_EQ(sim.state().q.data(), q);
  EXPECT_EQ(sim.time(), 0.5);
}

}  // namespace
}  // namespace loopsim
