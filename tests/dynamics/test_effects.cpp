// Force elements against closed forms: a damped spring-mass oscillator, a constant joint torque,
// load tables; and that an effect the scene does not name is not computed.
#include <gtest/gtest.h>

#include <cmath>

#include "dynamics/constraints.hpp"
#include "dynamics/effects.hpp"
#include "sim/simulation.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

Model load(const std::string& path) {
  Diagnostics d;
  return load_model(path, {}, d);
}

struct Positions : OutputSink {
  std::vector<double> t, x;
  const Model& m;
  explicit Positions(const Model& model) : m(model) {}
  void sample(double tt, const VecX& q, const VecX&, const VecX&) override {
    t.push_back(tt);
    x.push_back(joint_coordinate(m, 0, q, 0.0));
  }
};

Scene scene(const std::string& model, std::vector<std::string> effects) {
  Scene s;
  s.file = s.name = "test";
  s.model = model;
  s.duration = 2.0;
  s.effects = effects;
  s.outputs.every = 0.05;
  s.solver.tolerance = 1e-11;
  s.solver.projection_tolerance = 1e-12;
  return s;
}

TEST(Effects, SpringDamperOscillatorMatchesTheClosedForm) {
  // m ẍ + c ẋ + k x = 0, x(0) = 0.1: x = e^{−ζω t}(x0 cos ω_d t + (ζω x0/ω_d) sin ω_d t),
  // ω = √(k/m) = 10, ζ = c/(2√(km)) = 0.1. Gravity off (it would act across the axis anyway).
  const std::string path = test::data("spring_slider.urdf");
  const Model m = load(path);
  Scene s = scene(path, {"springs", "dampers"});
  s.initial["slide"].position = 0.1;
  Simulation sim(m, s);
  State st = sim.initial_state();
  Positions rec(m);
  ASSERT_TRUE(sim.run(st, {&rec}).ok);
  const double w = 10.0, z = 0.1, wd = w * std::sqrt(1 - z * z), x0 = 0.1;
  for (size_t k = 0; k < rec.t.size(); ++k) {
    const double t = rec.t[k];
    const double exact = std::exp(-z * w * t) * (x0 * std::cos(wd * t) + z * w * x0 / wd * std::sin(wd * t));
    // dopri5 at 1e-11 over 2 s (3 periods): errors ~1e-10; 1e-8 leaves room for the output
    // interpolation (cubic Hermite, h⁴ with h ≈ 5 ms: ~1e-9 of the 0.1 m amplitude).
    EXPECT_NEAR(rec.x[k], exact, 1e-8) << "t = " << t;
  }
}

TEST(Effects, EffectsNotNamedAreNotComputed) {
  const std::string path = test::data("spring_slider.urdf");
  const Model m = load(path);
  // Only the spring: undamped, so energy is tracked and conserved.
  Scene s = scene(path, {"springs"});
  s.initial["slide"].position = 0.1;
  Simulation sim(m, s);
  EXPECT_TRUE(sim.effects().springs);
  EXPECT_FALSE(sim.effects().dampers);
  EXPECT_FALSE(sim.effects().gravity);
  State st = sim.initial_state();
  const RunResult r = sim.run(st, {});
  ASSERT_TRUE(r.stats.energy_tracked);
  EXPECT_NEAR(r.stats.energy_initial, 0.5 * 200 * 0.01, 1e-12);
  EXPECT_LT(r.stats.max_energy_drift, 1e-8);
  // Nothing named at all: the slider stays where it is.
  Scene still = scene(path, {});
  still.initial["slide"].position = 0.1;
  Simulation quiet(m, still);
  State st2 = quiet.initial_state();
  Positions rec(m);
  ASSERT_TRUE(quiet.run(st2, {&rec}).ok);
  EXPECT_NEAR(rec.x.back(), 0.1, 1e-12);
}

TEST(Effects, OmittedEffectsMeanEveryModelEffectPlusGravity) {
  const Model m = load(test::data("spring_slider.urdf"));
  Scene s = scene(test::data("spring_slider.urdf"), {});
  s.effects.reset();
  const Effects e = make_effects(m, s);
  EXPECT_TRUE(e.gravity && e.springs && e.dampers);
  EXPECT_FALSE(e.joint_damping);
}

TEST(Effects, ConstantTorqueSpinsAWheelUniformly) {
  // θ = τ t² / (2 J) for a wheel of J = 0.05 about its axle (the pendulum's arm, gravity off).
  const std::string path = test::models("examples/pendulum.urdf");
  const Model m = load(path);
  Scene s = scene(path, {});
  s.solver.tolerance = 1e-13;  // measured errors 2.3e-9, 1.3e-9, < 1e-9 at 1e-9, 1e-11, 1e-13
  s.loads.push_back({"pivot", 0.2, {}, {}});
  Simulation sim(m, s);
  State st = sim.initial_state();
  Positions rec(m);
  ASSERT_TRUE(sim.run(st, {&rec}).ok);
  const double J = 1.0 + 1e-3;  // m l² + J_bob about the pivot axis
  for (size_t k = 0; k < rec.t.size(); ++k) EXPECT_NEAR(rec.x[k], 0.2 * rec.t[k] * rec.t[k] / (2 * J), 1e-9);
}

TEST(Effects, LoadTablesInterpolateLinearlyAndHoldOutside) {
  JointLoad l;
  l.table = {{1.0, 0.0}, {2.0, 10.0}, {4.0, 0.0}};
  EXPECT_DOUBLE_EQ(l.at(0.0), 0.0);
  EXPECT_DOUBLE_EQ(l.at(1.5), 5.0);
  EXPECT_DOUBLE_EQ(l.at(3.0), 5.0);
  EXPECT_DOUBLE_EQ(l.at(9.0), 0.0);
}

TEST(Effects, UnknownLoadJointIsAnErrorAtTheSceneLine) {
  const Model m = load(test::data("spring_slider.urdf"));
  Scene s = scene(test::data("spring_slider.urdf"), {});
  s.loads.push_back({"nope", 1.0, {}, {"scene.yaml", 7}});
  try {
    make_effects(m, s);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().line, 7);
    EXPECT_NE(std::string(e.what()).find("load on unknown joint 'nope'"), std::string::npos);
  }
}

}  // namespace
}  // namespace loopsim
