// <joint_spring> (dynamics/joint_springs.cpp), the element that reads its own model element
// (model/model_element.hpp): held to closed-form motions (a damped torsion oscillator, a slider
// on a spring), to −∇V by finite differences on a loop closure, to energy conservation on the
// four-bar, and its reader, builder, overrides and report to the same one-line errors as every
// other element.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dynamics/effects.hpp"
#include "dynamics/force_element.hpp"
#include "io/model_report.hpp"
#include "loopsim/loopsim.hpp"
#include "model/model_overrides.hpp"
#include "parse/scene_yaml.hpp"
#include "solver/perturbation.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

// A rotor about the world z axis through its COM (izz = 0.5 kg·m²), or a 2 kg slider along x.
std::string rotor(const std::string& spring) {
  return test::robot(R"(  <link name="world"/>
  <link name="rotor"><inertial><mass value="3"/><inertia ixx="0.3" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.5"/></inertial></link>
  <joint name="hinge" type="continuous"><parent link="world"/><child link="rotor"/><axis xyz="0 0 1"/></joint>
)" + spring);
}
std::string slider(const std::string& spring) {
  return test::robot(R"(  <link name="world"/>
  <link name="block"><inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="rail" type="prismatic"><parent link="world"/><child link="block"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="0" velocity="0"/></joint>
)" + spring);
}

const ForceElement* joint_springs() {
  for (const ForceElementEntry& row : force_element_table())
    if (row.name == "joint_springs") return row.element;
  return nullptr;
}

Scene scene_for(const std::string& file, double duration, std::vector<std::string> effects) {
  Scene s;
  s.file = "test.yaml";
  s.name = "test";
  s.model = file;
  s.duration = duration;
  s.effects = std::move(effects);
  s.outputs.every = 0.05;
  s.solver.tolerance = 1e-11;
  s.solver.projection_tolerance = 1e-12;
  return s;
}

// The damped torsion oscillator x = θ − θ_ref, I ẍ + c ẋ + k x = 0, from θ = 0 at rest:
// x(t) = x0 e^{−ζω t} (cos ω_d t + ζω/ω_d sin ω_d t), x0 = −θ_ref, ω = √(k/I), ζ = c/(2√(kI)).
// I = 0.5, k = 2, c = 0.1: ω = 2 rad/s, ζ = 0.05, 3 periods in 10 s. dopri5 at rtol = atol = 1e-11:
// the global error over 10 s is a few 1e-11 per unit of growth (the oscillator does not amplify
// errors), so 1e-8 rad leaves two decades; a torque off by a term of the gradient (a sign, a factor
// of the axis) changes θ by O(θ_ref) = 0.3.
TEST(JointSprings, DampedTorsionOscillatorFollowsTheClosedForm) {
  const double k = 2.0, c = 0.1, I = 0.5, ref = 0.3;
  const std::string xml = rotor("  <joint_spring name=\"return\" joint=\"hinge\" stiffness=\"2\" damping=\"0.1\" reference=\"0.3\"/>\n");
  const Model model = test::build(xml);
  ASSERT_EQ(model.elements.size(), 1u);
  const Scene scene = scene_for(model.file, 10.0, {"joint_springs"});
  Simulation sim(model, scene);
  sim.start(sim.initial_state(), {});
  const double w = std::sqrt(k / I), zeta = c / (2 * std::sqrt(k * I)), wd = w * std::sqrt(1 - zeta * zeta), x0 = -ref;
  double worst = 0.0;
  for (double t = 0.5; t <= 10.0 + 1e-12; t += 0.5) {
    sim.advance_to(t);
    const double x = x0 * std::exp(-zeta * w * t) * (std::cos(wd * t) + zeta * w / wd * std::sin(wd * t));
    EXPECT_NEAR(sim.joint_position("hinge"), ref + x, 1e-8) << "t = " << t;
    worst = std::max(worst, std::abs(sim.joint_position("hinge") - ref - x));
  }
  const RunResult r = sim.finish();
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_FALSE(r.stats.energy_tracked) << "a damped spring does not conserve energy";
  std::printf("[measured] damped torsion oscillator: max |θ − θ_exact| = %.3g rad over 10 s\n", worst);
}

// A slider on a spring, x(t) = x_ref (1 − cos ω t), ω = √(k/m) = √(50/2) = 5 rad/s: the force acts
// along a prismatic coordinate too. Same integrator argument as above: 1e-8 m of a 0.2 m swing.
// Undamped, the effect is conservative: the run tracks the energy, and its drift stays at the
// integrator's level (rtol 1e-11 over 4 s: 1e-8 of the 0.25 J it holds is a generous bound).
TEST(JointSprings, SliderOnASpringOscillatesAndConservesEnergy) {
  const std::string xml = slider("  <joint_spring name=\"s\" joint=\"rail\" stiffness=\"50\" reference=\"0.1\"/>\n");
  const Model model = test::build(xml);
  const Scene scene = scene_for(model.file, 4.0, {"joint_springs"});
  Simulation sim(model, scene);
  sim.start(sim.initial_state(), {});
  for (double t = 0.25; t <= 4.0 + 1e-12; t += 0.25) {
    sim.advance_to(t);
    EXPECT_NEAR(sim.joint_position("rail"), 0.1 * (1 - std::cos(5 * t)), 1e-8) << "t = " << t;
  }
  const RunResult r = sim.finish();
  ASSERT_TRUE(r.ok) << r.failure;
  ASSERT_TRUE(r.stats.energy_tracked);
  EXPECT_NEAR(r.stats.energy_initial, 0.5 * 50 * 0.1 * 0.1, 1e-12);
  EXPECT_LT(r.stats.max_energy_drift, 1e-8 * 0.25);
}

// The four-bar with a spring on its loop closure (both of the loop's bodies move): the force is
// −∂V/∂x along every increment coordinate at perturbed poses (central differences, h = 1e-6;
// truncation h²/6·k·O(1) ~ 1e-11; rounding ε/h·|V| ~ 1e-9 for V ≲ 10 J: bound 1e-7 N·m), and the
// run under gravity and the spring conserves energy (dopri5 rtol 1e-11, 3 s: drift ≤ 1e-7 of
// the energy scale, against a spring torque of O(10 N·m) that a wrong gradient would put out of
// balance at once).
TEST(JointSprings, OnALoopClosureTheForceIsMinusTheGradientAndEnergyIsConserved) {
  std::string xml = test::read_text(test::models("examples/four_bar.urdf"));
  const auto end = xml.rfind("</robot>");
  ASSERT_NE(end, std::string::npos);
  xml.insert(end, "  <joint_spring name=\"rocker_spring\" joint=\"coupler_rocker\" stiffness=\"40\" reference=\"0.7\"/>\n"
                  "  <joint_spring name=\"crank_spring\" joint=\"crank_pivot\" stiffness=\"15\" reference=\"-0.4\"/>\n");
  Diagnostics d;
  const Model model = build_model(parse_urdf_string(xml, test::models("examples/four_bar.urdf"), test::models("examples"), {}, d), d);
  ASSERT_EQ(model.elements.size(), 2u);
  Scene scene = scene_for(model.file, 3.0, {"gravity", "joint_springs"});
  scene.gravity = Vec3(0, -9.81, 0);
  const Effects e = [&] {
    Scene only = scene;
    only.effects = std::vector<std::string>{"joint_springs"};
    return make_effects(model, only);
  }();
  Perturbation p(7);
  for (int trial = 0; trial < 5; ++trial) {
    VecX q = forward_kinematics(model);
    p.apply(q, model.nb(), 0.05, 0.4);
    VecX Q;
    generalized_forces(model, e, 0.0, q, VecX::Zero(model.ngc()), VecX(), Q);
    // without the gyroscopic terms (v = 0 makes them zero)
    const double h = 1e-6;
    for (int i = 0; i < model.ngc(); ++i) {
      VecX dq = VecX::Zero(model.ngc());
      dq(i) = h;
      VecX qp = q, qm = q;
      apply_increment(qp, dq);
      apply_increment(qm, -dq);
      const double fd = -(potential_energy(model, e, qp) - potential_energy(model, e, qm)) / (2 * h);
      EXPECT_NEAR(Q(i), fd, 1e-7) << "trial " << trial << " coordinate " << i;
    }
  }
  Simulation sim(model, scene);
  State s = sim.initial_state();
  const RunResult r = sim.run(s, {});
  ASSERT_TRUE(r.ok) << r.failure;
  ASSERT_TRUE(r.stats.energy_tracked);
  EXPECT_LT(r.stats.max_energy_drift, 1e-7 * std::max(1.0, std::abs(r.stats.energy_initial)));
}

// Not listed in `effects`: not made, no force. Listed without any <joint_spring>: an error at the
// effects line. Omitted `effects`: made, since the model has one.
TEST(JointSprings, TheEffectActsOnlyWhereTheSceneListsIt) {
  const Model model = test::build(rotor("  <joint_spring name=\"r\" joint=\"hinge\" stiffness=\"2\"/>\n"));
  const Model bare = test::build(rotor(""));
  Scene s = scene_for(model.file, 1.0, {"gravity"});
  const Effects off = make_effects(model, s);
  EXPECT_EQ(off.part(joint_springs()), nullptr);
  s.effects.reset();
  const Effects on = make_effects(model, s);
  EXPECT_NE(on.part(joint_springs()), nullptr);
  EXPECT_EQ(make_effects(bare, s).part(joint_springs()), nullptr);
  s.effects = std::vector<std::string>{"joint_springs"};
  s.effects_where = {"scene.yaml", 4};
  try {
    make_effects(bare, s);
    FAIL() << "no error";
  } catch (const InputError& err) {
    EXPECT_EQ(err.where().line, 4);
    EXPECT_NE(std::string(err.what()).find("has no <joint_spring>"), std::string::npos) << err.what();
  }
}

// Bad elements: one line each, at the element's line, naming it.
TEST(JointSprings, BadElementsAreOneLineErrorsAtTheirLine) {
  struct Case {
    std::string element, message;
  };
  const std::vector<Case> cases = {
      {"<joint_spring name=\"a\" joint=\"nope\" stiffness=\"1\"/>", "joint_spring 'a' names unknown joint 'nope'"},
      {"<joint_spring name=\"a\" joint=\"hinge\" stiffness=\"-1\"/>", "joint_spring 'a' needs a non-negative stiffness and damping"},
      {"<joint_spring name=\"a\" joint=\"hinge\" stiffness=\"stiff\"/>", "attribute 'stiffness' of <joint_spring> must be 1 finite number"},
      {"<joint_spring name=\"a\" joint=\"hinge\" damping=\"nan\"/>", "attribute 'damping' of <joint_spring> must be 1 finite number"},
      {"<joint_spring name=\"a\" joint=\"hinge\"/>", "<joint_spring> 'a' needs a 'stiffness' or a 'damping' attribute"},
      {"<joint_spring name=\"a\" stiffness=\"1\"/>", "<joint_spring> 'a' needs a 'joint' attribute"},
      {"<joint_spring joint=\"hinge\" stiffness=\"1\"/>", "<joint_spring> needs a 'name' attribute"},
      {"<joint_spring name=\"a\" joint=\"weld\" stiffness=\"1\"/>", "joint_spring 'a' names joint 'weld', which is fixed"},
      {"<joint_spring name=\"a\" joint=\"ball\" stiffness=\"1\"/>", "joint_spring 'a' names joint 'ball', which has no single coordinate"},
      {"<joint_spring name=\"a\" joint=\"hinge\" stiffness=\"1\"/>\n<joint_spring name=\"a\" joint=\"hinge\" damping=\"1\"/>",
       "joint_spring 'a' is declared twice (first at line"},
  };
  const std::string extra = R"(  <link name="tip"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="rotor"/><child link="tip"/></joint>
  <link name="bob"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="ball_base" type="floating"><parent link="world"/><child link="bob"/></joint>
  <loop name="ball" type="spherical"><predecessor link="rotor"/><successor link="bob"/></loop>
)";
  for (const Case& c : cases) {
    const std::string xml = rotor(extra + "  " + c.element + "\n");
    const int line = test::line_of(xml, c.element.substr(0, c.element.find('\n')) ) + (c.message.find("twice") != std::string::npos ? 1 : 0);
    try {
      test::build(xml);
      ADD_FAILURE() << "no error for " << c.element;
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().line, line) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
  }
}

// Its attributes are checked like every element's: an unknown one is a warning at its line.
TEST(JointSprings, AnUnknownAttributeIsAWarningAtItsLine) {
  const std::string xml = rotor("  <joint_spring name=\"r\" joint=\"hinge\" stiffness=\"2\" stifness=\"3\"/>\n");
  Diagnostics d;
  test::build(xml, d);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].where.line, test::line_of(xml, "<joint_spring"));
  EXPECT_NE(d.warnings[0].message.find("unknown attribute 'stifness' on <joint_spring> is ignored"), std::string::npos) << d.warnings[0].message;
}

// model_overrides reach its numbers (a sweep over the spring's stiffness), the scene reader knows
// them, and the check report counts the element.
TEST(JointSprings, OverridesReachItsNumbersAndTheReportCountsIt) {
  Diagnostics d;
  RobotSpec spec = test::parse(rotor("  <joint_spring name=\"r\" joint=\"hinge\" stiffness=\"2\"/>\n"), d);
  const Scene scene = parse_scene_string("model: m.urdf\nmodel_overrides:\n  joint_spring: {r: {stiffness: 8, reference: 0.25}}\n", "t.yaml", "/d");
  const std::vector<AppliedOverride> applied = apply_model_overrides(scene.model_overrides, spec);
  ASSERT_EQ(applied.size(), 2u);
  EXPECT_EQ(applied[0].names, std::vector<std::string>{"r"});
  EXPECT_EQ(applied[0].previous, std::vector<std::vector<double>>{{2.0}});
  const Model model = build_model(spec, d);
  // k = 8, θ_ref = 0.25: at θ = 0 the torque is 8·0.25 = 2 N·m about z.
  Scene s = scene_for(model.file, 1.0, {"joint_springs"});
  const Effects e = make_effects(model, s);
  VecX Q;
  const VecX q = forward_kinematics(model);
  generalized_forces(model, e, 0.0, q, VecX::Zero(model.ngc()), VecX(), Q);
  EXPECT_NEAR(Q(5), 2.0, 1e-14);
  try {
    parse_scene_string("model: m.urdf\nmodel_overrides:\n  joint_spring: {r: {stiff: 8}}\n", "t.yaml", "/d");
    FAIL() << "no error";
  } catch (const InputError& err) {
    EXPECT_EQ(err.where().line, 3);
    EXPECT_NE(std::string(err.what()).find("unknown attribute 'stiff' of joint_spring"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("stiffness, damping, reference"), std::string::npos) << err.what();
  }
  try {
    RobotSpec again = test::parse(rotor("  <joint_spring name=\"r\" joint=\"hinge\" stiffness=\"2\"/>\n"), d);
    apply_model_overrides(parse_scene_string("model: m.urdf\nmodel_overrides:\n  joint_spring: {q: {stiffness: 8}}\n", "t.yaml", "/d").model_overrides,
                          again);
    FAIL() << "no error";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("the model has no joint_spring 'q' (it has: r)"), std::string::npos) << err.what();
  }
  bool counted = false;
  for (const ElementCount& c : force_element_counts(model))
    if (c.key == "joint_springs") {
      counted = true;
      EXPECT_EQ(c.count, 1u);
      EXPECT_EQ(c.label, "joint springs");
    }
  EXPECT_TRUE(counted);
}

}  // namespace
}  // namespace loopsim
