// The solver held to things nobody here wrote: an independent joint-coordinate integration, the
// quadratic convergence the paper proves for Eq. 17, conservation of energy, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <iostream>

#include "dynamics/constraints.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/kinematics.hpp"
#include "sim/simulation.hpp"
#include "solver/assembly.hpp"
#include "solver/mobility.hpp"
#include "solver/perturbation.hpp"
#include "solver/projection.hpp"
#include "test_util.hpp"
#include "vehicle/vehicle_control.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;

Model load(const std::string& path) {
  Diagnostics d;
  return load_model(path, {}, d);
}

// Collects every output row.
struct Recorder : OutputSink {
  std::vector<double> t;
  std::vector<VecX> q, v;
  void sample(double tt, const VecX& qq, const VecX& vv, const VecX&) override {
    t.push_back(tt);
    q.push_back(qq);
    v.push_back(vv);
  }
};

Scene scene_for(const std::string& model, double duration) {
  Scene s;
  s.file = "test.yaml";
  s.name = "test";
  s.model = model;
  s.duration = duration;
  s.effects = std::vector<std::string>{"gravity"};
  s.outputs.every = 0.1;
  return s;
}

// Classic RK4 in joint coordinates with a fixed step (independent of loopsim's integrators).
std::vector<double> rk4(std::function<std::vector<double>(const std::vector<double>&)> f, std::vector<double> y, double T, double h) {
  const int n = static_cast<int>(std::round(T / h));
  auto axpy = [](const std::vector<double>& a, double s, const std::vector<double>& b) {
    std::vector<double> r(a.size());
    for (size_t i = 0; i < a.size(); ++i) r[i] = a[i] + s * b[i];
    return r;
  };
  for (int k = 0; k < n; ++k) {
    const auto k1 = f(y), k2 = f(axpy(y, h / 2, k1)), k3 = f(axpy(y, h / 2, k2)), k4 = f(axpy(y, h, k3));
    for (size_t i = 0; i < y.size(); ++i) y[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  }
  return y;
}

constexpr double kG = 9.81;

TEST(Simulation, PendulumAgreesWithJointCoordinateIntegration) {
  // θ̈ (m l² + J) = m g l cos θ for rotation θ about +y (the bob at (l cos θ, 0, −l sin θ)).
  const Model m = load(test::models("examples/pendulum.urdf"));
  Scene s = scene_for(test::models("examples/pendulum.urdf"), 10.0);
  s.solver.tolerance = 1e-12;
  s.solver.projection_tolerance = 1e-13;
  Simulation sim(m, s);
  State st = sim.initial_state();
  Recorder rec;
  ASSERT_TRUE(sim.run(st, {&rec}).ok);
  const double ml2 = 1.0 + 1e-3;
  const auto f = [&](const std::vector<double>& y) { return std::vector<double>{y[1], kG * std::cos(y[0]) / ml2}; };
  double worst = 0;
  for (size_t k = 0; k < rec.t.size(); k += 10) {
    const auto ref = rk4(f, {0.0, 0.0}, rec.t[k], 1e-4);
    const double theta = joint_coordinate(m, 0, rec.q[k], ref[0]);
    worst = std::max(worst, std::abs(theta - ref[0]));
  }
  // Both solutions are accurate to ~1e-11 (dopri5 at 1e-12, RK4 with h = 1e-4: h⁴ ≈ 1e-16 per
  // unit time times the growth of errors over ~4 periods); the issue's bound is 1e-9.
  EXPECT_LT(worst, 1e-9) << worst;
}

TEST(Simulation, DoublePendulumAgreesWithJointCoordinateIntegration) {
  const std::string path = test::data("double_pendulum.urdf");
  const Model m = load(path);
  Scene s = scene_for(path, 10.0);
  s.solver.tolerance = 1e-13;
  s.solver.projection_tolerance = 1e-13;
  const double th1 = 1.2, th2 = 0.4;  // below horizontal; a moderate, regular swing
  s.initial["j1"].position = th1;
  s.initial["j2"].position = th2;
  Simulation sim(m, s);
  State st = sim.initial_state();
  Recorder rec;
  ASSERT_TRUE(sim.run(st, {&rec}).ok);
  // Lagrange's equations in absolute angles φ1 = θ1, φ2 = θ1 + θ2 (see the URDF's comment).
  const double m1 = 2, l1c = 0.6, I1 = 0.05, l1 = 1.0, m2 = 1, l2c = 0.4, I2 = 0.02;
  const auto f = [&](const std::vector<double>& y) {
    const double p1 = y[0], p2 = y[1], w1 = y[2], w2 = y[3];
    const double k = m2 * l1 * l2c, c = std::cos(p1 - p2), sn = std::sin(p1 - p2);
    const double M11 = m1 * l1c * l1c + I1 + m2 * l1 * l1, M22 = m2 * l2c * l2c + I2, M12 = k * c;
    const double r1 = -k * sn * w2 * w2 + kG * (m1 * l1c + m2 * l1) * std::cos(p1);
    const double r2 = k * sn * w1 * w1 + kG * m2 * l2c * std::cos(p2);
    const double det = M11 * M22 - M12 * M12;
    return std::vector<double>{w1, w2, (M22 * r1 - M12 * r2) / det, (M11 * r2 - M12 * r1) / det};
  };
  double worst = 0;
  std::vector<double> y{th1, th1 + th2, 0, 0};
  double t = 0;
  for (size_t k = 0; k < rec.t.size(); ++k) {
    y = rk4(f, y, rec.t[k] - t, 1e-4);
    t = rec.t[k];
    const double a1 = joint_coordinate(m, 0, rec.q[k], y[0]);
    const double a2 = joint_coordinate(m, 1, rec.q[k], y[1] - y[0]);
    worst = std::max({worst, std::abs(a1 - y[0]), std::abs(a2 - (y[1] - y[0]))});
  }
  // dopri5 global errors here: 9.4e-9, 1.8e-9 at tolerances 1e-11, 1e-12 (10 s, a few swings);
  // the reference RK4 (h = 1e-4) is accurate to ~1e-12. The issue asks for 1e-9.
  EXPECT_LT(worst, 1e-9) << worst;
}

// A scene driver (scene.hpp, DriverSettings) on the double pendulum's first joint: φ1 = f(t)
// exactly, and the free second joint swings on a prescribed pivot motion, φ̈2 = (r2 − M12 f̈)/M22
// (the second of Lagrange's equations above with φ̈1 = f̈), which only comes out right when the
// driver's acceleration f̈ reaches Eq. 23 (Φ_tt) and its rate ḟ Eq. 21 (Φ_t). Sine and
// half-cosine ramp, each with dopri5 at 1e-12.
TEST(Simulation, SceneDriverPrescribesAJointAndItsAcceleration) {
  const fs::path dir = test::fresh_dir("scene_driver");
  fs::create_directories(dir);
  std::ifstream in(test::data("double_pendulum.urdf"));
  std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  urdf.insert(urdf.rfind("</robot>"), "  <driver name=\"shoulder\" joint=\"j1\"/>\n");
  const fs::path path = dir / "driven.urdf";
  std::ofstream(path) << urdf;
  const Model m = load(path.string());
  ASSERT_EQ(m.drivers.size(), 1u);
  const double m2 = 1, l1 = 1.0, l2c = 0.4, I2 = 0.02, th2 = 0.4;
  DriverSettings sine;
  sine.kind = DriverSettings::Kind::Sine;
  sine.amplitude = 0.3;
  sine.frequency_hz = 0.7;
  sine.phase_deg = 20;
  sine.offset = 1.2;
  DriverSettings ramp;
  ramp.kind = DriverSettings::Kind::Ramp;
  ramp.t0 = 0.5;
  ramp.t1 = 2.5;
  ramp.from = 1.2;
  ramp.to = 0.4;
  for (const DriverSettings& d : {sine, ramp}) {
    SCOPED_TRACE(d.kind == DriverSettings::Kind::Sine ? "sine" : "ramp");
    Scene s = scene_for(path.string(), 4.0);
    s.solver.tolerance = 1e-12;
    s.solver.projection_tolerance = 1e-13;
    s.drivers["shoulder"] = d;
    DriverProfile prof;
    prof.kind = d.kind;
    prof.shape = d;
    s.initial["j2"].position = th2;
    s.initial["j2"].velocity = 0.0;  // given: the rates not given are those of least kinetic energy
    s.initial["j1"].position = prof.at(0).value;
    s.initial["j1"].velocity = prof.at(0).rate;
    Simulation sim(m, s);
    State st = sim.initial_state();
    Recorder rec;
    ASSERT_TRUE(sim.run(st, {&rec}).ok);
    // y = (φ2, φ̇2) at time t, the pivot's motion from the profile.
    double t = 0;
    bool step_end = false;  // the last stage of a step takes the motion leading up to its end
    const auto f = [&](const std::vector<double>& y) {
      double ts = t;  // n·h carries rounding: a stage meant to be at a corner is put on it
      for (double c : prof.corners())
        if (std::abs(ts - c) < 1e-9) ts = c;
      const DriverMotion a = prof.at(ts, step_end);
      const double k = m2 * l1 * l2c, c = std::cos(a.value - y[0]), sn = std::sin(a.value - y[0]);
      const double r2 = k * sn * a.rate * a.rate + kG * m2 * l2c * std::cos(y[0]);
      return std::vector<double>{y[1], (r2 - k * c * a.accel) / (m2 * l2c * l2c + I2)};
    };
    // RK4 with the time advanced per stage (the system is not autonomous).
    std::vector<double> y{prof.at(0).value + th2, prof.at(0).rate};
    const double h = 1e-4;
    double worst_driven = 0, worst_free = 0;
    size_t k = 0;
    for (int n = 0; k < rec.t.size(); ++n) {
      if (std::abs(n * h - rec.t[k]) < 0.5 * h) {
        const double a1 = joint_coordinate(m, 0, rec.q[k], prof.at(rec.t[k]).value);
        const double a2 = joint_coordinate(m, 1, rec.q[k], y[0] - a1);
        worst_driven = std::max(worst_driven, std::abs(a1 - prof.at(rec.t[k]).value));
        worst_free = std::max(worst_free, std::abs(a2 - (y[0] - prof.at(rec.t[k]).value)));
        ++k;
      }
      auto axpy = [](const std::vector<double>& a, double sc, const std::vector<double>& b) {
        return std::vector<double>{a[0] + sc * b[0], a[1] + sc * b[1]};
      };
      t = n * h;
      const auto k1 = f(y);
      t = n * h + h / 2;
      const auto k2 = f(axpy(y, h / 2, k1)), k3 = f(axpy(y, h / 2, k2));
      t = n * h + h;
      step_end = true;
      const auto k4 = f(axpy(y, h, k3));
      step_end = false;
      for (int i = 0; i < 2; ++i) y[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
    // Samples between steps come from the step's cubic Hermite (O(h⁴), dopri5 at 1e-12: ~1e-10
    // on the driven joint, which every projection puts on f at the steps themselves); the free
    // joint carries dopri5's global error over a few swings (≤ 1e-9, as in the test above). The
    // ramp's f̈ jumps at t0 and t1: the step loop lands there and both solutions take the motion
    // on the step's own side of the corner, so nothing of O(h·jump) is left.
    EXPECT_LT(worst_driven, 1e-9);
    EXPECT_LT(worst_free, 1e-9) << worst_free;
  }
  // A name the model does not have is one line at the scene's line.
  Scene bad = scene_for(path.string(), 1.0);
  DriverSettings unknown = sine;
  unknown.where = {"s.yaml", 7};
  bad.drivers["elbow"] = unknown;
  try {
    make_effects(m, bad);
    FAIL() << "no error for an unknown driver";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "s.yaml:7: error: drivers names unknown driver 'elbow' (the model's <driver> elements: shoulder)");
  }
  fs::remove_all(dir);
}

// Rack and pinion as a coupling row between a revolute and a prismatic joint (`<mimic>` on the
// rack: x = r·θ). A torque τ on the pinion accelerates both as one inertia I + m r²:
// θ(t) = ½ τ/(I + m r²) t², x = r θ, and the row transmits F = τ·m r/(I + m r²) to the rack.
// Checked for the gear radius r over two decades, dopri5 at 1e-12.
TEST(Simulation, RackAndPinionCouplingMovesAsOneInertia) {
  const double I = 0.02, m = 3.0, tau = 0.7, T = 1.5;
  for (double r : {0.005, 0.05, 0.5}) {
    SCOPED_TRACE(r);
    const fs::path dir = test::fresh_dir("rack_pinion");
    fs::create_directories(dir);
    std::ostringstream xml;
    xml << "  <link name=\"world\"/>\n"
        << "  <link name=\"pinion\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"" << I
        << "\"/></inertial></link>\n"
        << "  <link name=\"rack\"><inertial><mass value=\"" << m
        << "\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\n"
        << "  <joint name=\"pinion\" type=\"continuous\"><parent link=\"world\"/><child link=\"pinion\"/><axis xyz=\"0 0 1\"/></joint>\n"
        << "  <joint name=\"rack\" type=\"prismatic\"><parent link=\"world\"/><child link=\"rack\"/><origin xyz=\"0 -0.1 0\"/>"
        << "<axis xyz=\"1 0 0\"/><limit lower=\"-100\" upper=\"100\" effort=\"1\" velocity=\"1\"/><mimic joint=\"pinion\" multiplier=\"" << r
        << "\"/></joint>\n";
    const fs::path path = dir / "rack.urdf";
    std::ofstream(path) << test::robot(xml.str());
    const Model model = load(path.string());
    Scene s = scene_for(path.string(), T);
    s.effects = std::vector<std::string>{};  // no gravity: the load alone
    s.solver.tolerance = 1e-12;
    s.solver.projection_tolerance = 1e-13;
    LoadSpec load;
    load.joint = "pinion";
    load.effort = tau;
    s.loads.push_back(load);
    Simulation sim(model, s);
    State st = sim.initial_state();
    Recorder rec;
    const RunResult run = sim.run(st, {&rec});
    ASSERT_TRUE(run.ok);
    const double alpha = tau / (I + m * r * r);
    const int jp = model.find_joint("pinion"), jr = model.find_joint("rack");
    // At t = T, where the step loop lands (samples between steps are the step's cubic Hermite,
    // whose O(h⁴) error on the pinion's quaternion is not what is tested here).
    ASSERT_DOUBLE_EQ(rec.t.back(), T);
    const double theta = 0.5 * alpha * T * T;
    const double e_pinion = std::abs(joint_coordinate(model, jp, rec.q.back(), theta) - theta);
    const double e_rack = std::abs(joint_coordinate(model, jr, rec.q.back(), r * theta) - r * theta);
    // θ is quadratic in t, the pinion's Cartesian coordinates (its quaternion) are not: dopri5's
    // 1e-12 per step, accumulated over its steps (40 to 900), relative to θ(T) (1 to 39 rad).
    // Measured: 6e-14 to 4e-15 of θ(T); a wrong ratio or a lost coupling row is O(1).
    const double bound = static_cast<double>(run.stats.steps) * 1e-12 * theta;
    EXPECT_LT(e_pinion, bound);
    EXPECT_LT(e_rack / r, bound) << "the rack follows x = r·θ";
    fs::remove_all(dir);
  }
}

// The revolute–spherical composite (a massless rod, revolute on the predecessor, spherical on the
// successor: 2 rows, |d| = L and a·d = 0) against the same mechanism built from parts: a rod body
// on a revolute tree joint with a spherical loop to the bob. With the rod's mass 1e-6 of the
// bob's, the two move alike to that order; the composite has 2 fewer coordinates' worth of DOF
// bookkeeping (6 − 2 = 4 for the bob) and no light body in its mass matrix.
TEST(Simulation, RevoluteSphericalCompositeIsAMasslessRod) {
  const fs::path dir = test::fresh_dir("revsph");
  fs::create_directories(dir);
  const std::string bob =
      R"(  <link name="bob"><inertial><origin xyz="0.1 -0.2 -0.3"/><mass value="2"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.03"/></inertial></link>
  <joint name="bob_free" type="floating"><parent link="world"/><child link="bob"/><origin xyz="0.5 0 0"/></joint>
)";
  const std::string composite = test::robot("  <link name=\"world\"/>\n" + bob + R"(  <loop name="rod" type="revolute_spherical">
    <predecessor link="world"/><successor link="bob"/><axis xyz="0 0.6 0.8"/><length value="0.5"/>
  </loop>
)");
  const std::string parts = test::robot("  <link name=\"world\"/>\n" + bob + R"(  <link name="rod"><inertial><origin xyz="0.25 0 0"/><mass value="2e-6"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial></link>
  <joint name="hinge" type="continuous"><parent link="world"/><child link="rod"/><axis xyz="0 0.6 0.8"/></joint>
  <loop name="tip" type="spherical"><predecessor link="rod"><origin xyz="0.5 0 0"/></predecessor><successor link="bob"/></loop>
)");
  std::vector<std::vector<VecX>> poses;
  for (const std::string* xml : {&composite, &parts}) {
    const fs::path path = dir / (xml == &composite ? "composite.urdf" : "parts.urdf");
    std::ofstream(path) << *xml;
    const Model m = load(path.string());
    // 6 − 2 (composite); 12 − 5 − 3 (parts: the rod's spin about its own line is the hinge's).
    EXPECT_EQ(analyze_mobility(m).dof_rank, 4);
    Scene s = scene_for(path.string(), 1.0);
    s.solver.tolerance = 1e-11;
    s.solver.projection_tolerance = 1e-12;
    Simulation sim(m, s);
    State st = sim.initial_state();
    Recorder rec;
    ASSERT_TRUE(sim.run(st, {&rec}).ok);
    std::vector<VecX> bob_q;
    const int b = m.links[m.find_link("bob")].body;
    for (const VecX& q : rec.q) bob_q.push_back(q.segment<7>(7 * b));
    poses.push_back(bob_q);
    // The rod's end stays on its circle: |Q| = 0.5 and a·Q = 0 (Q the bob's link origin).
    const Vec3 Q = body_pose(rec.q.back(), b) * m.links[m.find_link("bob")].X_BL.p;
    EXPECT_NEAR(Q.norm(), 0.5, 1e-10);
    EXPECT_NEAR(Q.dot(Vec3(0, 0.6, 0.8)), 0.0, 1e-10);
  }
  ASSERT_EQ(poses[0].size(), poses[1].size());
  double worst = 0;
  for (size_t k = 0; k < poses[0].size(); ++k) worst = std::max(worst, (poses[0][k] - poses[1][k]).cwiseAbs().maxCoeff());
  // The rod's inertia, 1e-6 of the bob's, changes the motion by ~1e-6 of its size (0.5 m, 1 s of
  // swinging): ≤ 1e-6; the integrations themselves agree to ~1e-9. Measured 2.3e-7.
  std::printf("[measured] revolute_spherical against parts: max pose difference %.3g\n", worst);
  EXPECT_LT(worst, 1e-6) << worst;
  // It moved: the end pose is not the start pose (else the comparison says nothing).
  EXPECT_GT((poses[0].back() - poses[0].front()).cwiseAbs().maxCoeff(), 0.1);
  fs::remove_all(dir);
}

// One iteration of Eq. 17 from assembled four-bar poses perturbed by ε (all coordinates): the
// violation after it against the violation before, π₁ = C·π₀^p. The paper's convergence theorem
// gives p = 2 (Lagrange–Newton is Newton's method on ∇L = 0). Later iterations from a large
// perturbation converge more slowly than that: Eq. 17 uses W = M for the Hessian of the
// Lagrangian, dropping Σλᵢ∇²Φᵢ, a relative error of order |λ| ∝ |x⁰ − x*| that vanishes for the
// small corrections after an integration step.
double one_step_order(ProjectionMethod method, int iteration) {
  const Model m = load(test::models("examples/four_bar.urdf"));
  std::vector<double> before, after;
  for (double eps : {1e-2, 3e-3, 1e-3, 3e-4, 1e-4}) {
    VecX q = forward_kinematics(m, {{"crank_pivot", 0.7}});
    assemble_positions(m, q);
    KktSolver kkt(m, LinearSolverKind::Augmented);
    std::vector<char> active(m.ncn(), 1);
    for (int r : generic_rank(m, q).redundant_rows) active[r] = 0;  // as the simulator does
    kkt.set_active_rows(active);
    Perturbation(42).apply(q, m.nb(), eps, eps);
    ProjectionWorkspace ws(m);
    ProjectionOptions o;
    o.method = method;
    o.tolerance = 0.0;
    o.max_iterations = iteration + 1;
    o.record_history = true;
    const ProjectionResult r = project_positions(m, q, kkt, ws, o);
    if (r.history[iteration + 1] < 1e-12) continue;  // rounding level: no information about the order
    before.push_back(std::log(r.history[iteration]));
    after.push_back(std::log(r.history[iteration + 1]));
  }
  EXPECT_GE(before.size(), 3u);
  // Least-squares slope of log π₁ against log π₀.
  const double n = static_cast<double>(before.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t k = 0; k < before.size(); ++k) {
    sx += before[k];
    sy += after[k];
    sxx += before[k] * before[k];
    sxy += before[k] * after[k];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

TEST(Projection, PositionIterationConvergesQuadraticallyForMlpAndLp) {
  // ±0.1: the fit spans three decades of π₀; a linear (p = 1) or superlinear-but-not-quadratic
  // iteration would be far outside.
  const double mlp = one_step_order(ProjectionMethod::Mlp, 0), lp = one_step_order(ProjectionMethod::Lp, 0);
  std::cout << "measured order of Eq. 17: mlp " << mlp << ", lp " << lp << "\n";
  EXPECT_NEAR(mlp, 2.0, 0.1);
  EXPECT_NEAR(lp, 2.0, 0.1);
}

// project_positions(…, factorized = true), as the simulator calls it after a step whose last stage
// was evaluated at its end: the first Newton step solves with that stage's Release factorization
// instead of factorizing Φ_q again. From an assembled four-bar pose perturbed by 1e-7 (a step's
// drift), for Eq. 17 and 17-a, it must give the pose a fresh projection gives, with one
// factorization fewer. Both are the same Newton step solved to rounding against Φ_q at the same
// iterate (the refinement runs against it), so they agree to the solve's rounding on a 1e-7
// correction, κ·u·1e-7 ≈ 1e-20 for this well-conditioned pose: 1e-15 allows 10⁵ of that and is still
// 10⁻⁸ of the correction. With the redundant rows left on, every Release solve is released
// (those rows cannot be met by it): then it must factorize Exact and give the fresh result exactly.
// A factorization of another matrix object (a copy of Φ_q) is not reused: the same as fresh.
TEST(Projection, TheStepsLastFactorizationServesTheFirstNewtonStep) {
  const Model m = load(test::models("examples/four_bar.urdf"));
  for (bool redundant_on : {false, true})
    for (ProjectionMethod method : {ProjectionMethod::Mlp, ProjectionMethod::Lp}) {
      SCOPED_TRACE(std::string(redundant_on ? "redundant rows on, " : "") + (method == ProjectionMethod::Mlp ? "mlp" : "lp"));
      VecX q0 = forward_kinematics(m, {{"crank_pivot", 0.7}});
      assemble_positions(m, q0);
      std::vector<char> active(m.ncn(), 1);
      if (!redundant_on)
        for (int r : generic_rank(m, q0).redundant_rows) active[r] = 0;
      Perturbation(7).apply(q0, m.nb(), 1e-7, 1e-7);
      ProjectionOptions o;
      o.method = method;
      o.tolerance = 1e-10;
      VecX q_fresh = q0, q_reused = q0;
      KktSolver fresh(m, LinearSolverKind::Augmented), reused(m, LinearSolverKind::Augmented);
      fresh.set_active_rows(active);
      reused.set_active_rows(active);
      ProjectionWorkspace ws_fresh(m), ws_reused(m);
      const ProjectionResult a = project_positions(m, q_fresh, fresh, ws_fresh, o);
      evaluate_constraints(m, q_reused, ws_reused.constraints, ws_reused.phi, &ws_reused.J);
      ASSERT_TRUE(reused.factorize(ws_reused.J, Regularization::Release));  // the stage's factorization
      const long before = reused.factorizations();
      const ProjectionResult b = project_positions(m, q_reused, reused, ws_reused, o, true);
      ASSERT_TRUE(a.converged);
      ASSERT_TRUE(b.converged);
      EXPECT_EQ(a.iterations, b.iterations);
      if (redundant_on) {
        EXPECT_EQ(reused.factorizations() - before, fresh.factorizations());
        EXPECT_EQ(q_reused, q_fresh);
      } else {
        EXPECT_EQ(reused.factorizations() - before, fresh.factorizations() - 1);
        EXPECT_LE((q_reused - q_fresh).cwiseAbs().maxCoeff(), 1e-15);
      }
      VecX q_other = q0;
      KktSolver other(m, LinearSolverKind::Augmented);
      other.set_active_rows(active);
      ProjectionWorkspace ws_other(m);
      evaluate_constraints(m, q_other, ws_other.constraints, ws_other.phi, &ws_other.J);
      const RowSparse copy = ws_other.J;
      ASSERT_TRUE(other.factorize(copy, Regularization::Release));
      const long before_other = other.factorizations();
      project_positions(m, q_other, other, ws_other, o, true);
      EXPECT_EQ(other.factorizations() - before_other, fresh.factorizations());
      EXPECT_EQ(q_other, q_fresh);
    }
}

TEST(Simulation, ProjectionHoldsAfterEveryStepAndEnergyStaysBounded) {
  // The four-bar under gravity over 100 s at integrator tolerance 1e-6. mlp and lp keep π ≤ the
  // projection tolerance after every step, and the energy error is the integrator's own: measured
  // 8.7e-4 J at 10 s and 7.4e-3 J at 100 s (linear growth, dopri5 is not symplectic), so the bound
  // is 1e-3 of the initial kinetic energy (11.8 J), a factor 1.6 above the measurement. Unprojected
  // index-1 integration (none) with the same steps leaves the manifold (π = 0.23 at 100 s) and
  // drifts ~100× more in energy (0.71 J).
  const std::string path = test::models("examples/four_bar.urdf");
  const Model m = load(path);
  double drift_mlp = 0, T0 = 0;
  for (const char* method : {"mlp", "lp", "none"}) {
    Scene s = scene_for(path, 100.0);
    s.gravity = Vec3(0, -9.81, 0);
    s.initial["crank_pivot"].velocity = 2.0;
    s.solver.method = *method_from_name(method);
    s.solver.tolerance = 1e-6;
    s.solver.projection_tolerance = 1e-10;
    s.outputs.every = 1.0;
    Simulation sim(m, s);
    State st = sim.initial_state();
    T0 = kinetic_energy(m, st.v);
    const RunResult r = sim.run(st, {});
    ASSERT_TRUE(r.ok) << method << ": " << r.failure;
    ASSERT_TRUE(r.stats.energy_tracked);
    if (std::string(method) != "none") {
      EXPECT_LE(r.stats.max_position_violation, 1e-10) << method;
      EXPECT_LE(r.stats.max_velocity_violation, 1e-10) << method;
      EXPECT_LT(r.stats.max_energy_drift, 1e-3 * T0) << method;
      drift_mlp = r.stats.max_energy_drift;
    } else {
      EXPECT_GT(r.stats.max_position_violation, 1e-2) << "index-1 integration leaves the manifold";
      EXPECT_GT(r.stats.max_energy_drift, 10 * drift_mlp);
    }
  }
}

TEST(Simulation, EveryMethodAndIntegratorRunsTheExamples) {
  for (const char* model : {"examples/four_bar.urdf", "examples/spatial_slider_crank.urdf"}) {
    const Model m = load(test::models(model));
    for (const char* method : {"mlp", "lp", "baumgarte", "none"})
      for (const char* integrator : {"rk4", "dopri5", "abm", "implicit"}) {
        SCOPED_TRACE(std::string(model) + " " + method + " " + integrator);
        Scene s = scene_for(test::models(model), 0.5);
        s.initial[std::string(model).find("four") != std::string::npos ? "crank_pivot" : "crank_pivot"].velocity = 2.0;
        s.solver.method = *method_from_name(method);
        s.solver.integrator = *integrator_from_name(integrator);
        s.solver.tolerance = 1e-7;
        s.solver.step = 1e-3;
        Simulation sim(m, s);
        State st = sim.initial_state();
        const RunResult r = sim.run(st, {});
        ASSERT_TRUE(r.ok) << r.failure;
        EXPECT_DOUBLE_EQ(r.t_end, 0.5);
        // Projected methods hold the tolerance; the others stay near the manifold over 0.5 s.
        EXPECT_LT(r.stats.max_position_violation, std::string(method) == "mlp" || std::string(method) == "lp" ? 1e-10 : 1e-3);
      }
  }
}

TEST(Simulation, ParallelogramStaysOnItsBranchThroughSingularPositions) {
  // 10 s turning over: ~9 turns, 18 passes through the collinear position where the rank of Φ_q
  // drops and the anti-parallelogram branch meets this one. On the parallelogram branch the
  // coupler never turns; a branch switch would turn it by O(1) rad. The bound 1e-6 rad is far
  // above the integration error (measured 3.6e-11 with mlp/dopri5 at 1e-9) and far below a switch.
  const std::string path = test::models("examples/parallelogram.urdf");
  const Model m = load(path);
  const int coupler = m.find_body("coupler");
  for (const char* method : {"mlp", "lp"})
    for (const char* integrator : {"dopri5", "rk4", "abm", "implicit"}) {
      SCOPED_TRACE(std::string(method) + " " + integrator);
      Scene s = scene_for(path, std::string(integrator) == "implicit" ? 2.0 : 10.0);
      s.gravity = Vec3(0, -9.81, 0);
      s.initial["crank_pivot"].velocity = 4.0;
      s.solver.method = *method_from_name(method);
      s.solver.integrator = *integrator_from_name(integrator);
      s.solver.tolerance = 1e-9;
      s.solver.step = 1e-3;
      s.outputs.every = 0.01;
      Simulation sim(m, s);
      State st = sim.initial_state();
      Recorder rec;
      const RunResult r = sim.run(st, {&rec});
      ASSERT_TRUE(r.ok) << r.failure;
      double worst = 0;
      for (const VecX& q : rec.q) worst = std::max(worst, Eigen::AngleAxisd(body_quaternion(q, coupler)).angle());
      EXPECT_LT(worst, 1e-6);
      double angle = 0.0;  // unwrapped along the output rows
      for (const VecX& q : rec.q) angle = joint_coordinate(m, m.find_joint("crank_pivot"), q, angle);
      if (std::string(integrator) != "implicit") {
        EXPECT_GT(std::abs(angle), 2 * M_PI * 8) << "it must turn over";
      }
    }
}

TEST(Simulation, RunsAreBitwiseIdentical) {
  const std::string path = test::models("examples/spatial_slider_crank.urdf");
  const Model m = load(path);
  Scene s = scene_for(path, 1.0);
  s.loads.push_back({"crank_pivot", 0.02, {}, {}});
  Recorder a, b;
  for (Recorder* rec : {&a, &b}) {
    Simulation sim(m, s);
    State st = sim.initial_state();
    ASSERT_TRUE(sim.run(st, {rec}).ok);
  }
  ASSERT_EQ(a.q.size(), b.q.size());
  for (size_t k = 0; k < a.q.size(); ++k) {
    EXPECT_EQ(std::memcmp(a.q[k].data(), b.q[k].data(), sizeof(double) * a.q[k].size()), 0);
    EXPECT_EQ(std::memcmp(a.v[k].data(), b.v[k].data(), sizeof(double) * a.v[k].size()), 0);
  }
}

TEST(Simulation, AssemblyHoldsNamedCoordinates) {
  const std::string path = test::models("examples/four_bar.urdf");
  const Model m = load(path);
  Scene s = scene_for(path, 0.1);
  s.initial["crank_pivot"].position = 0.5;
  s.initial["crank_pivot"].velocity = -1.0;
  s.hold = {"crank_pivot"};
  Simulation sim(m, s);
  const State st = sim.initial_state();
  const int crank = m.find_joint("crank_pivot");
  EXPECT_NEAR(joint_coordinate(m, crank, st.q, 0.5), 0.5, 1e-12);
  EXPECT_NEAR(joint_coordinate_rates(m, crank, st.q, st.v, 0.5).rate, -1.0, 1e-10);
  ConstraintWorkspace ws(m);
  VecX phi;
  RowSparse J = make_constraint_jacobian(m);
  evaluate_constraints(m, st.q, ws, phi, &J);
  EXPECT_LT(phi.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((J * st.v).cwiseAbs().maxCoeff(), 1e-10);
}

}  // namespace
}  // namespace loopsim
