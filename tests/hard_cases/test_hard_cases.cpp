// Hard cases that must stay numerically stable, each a test with its reason: extreme mass ratios,
// a fast spinning top (gyroscopic terms), starting far from the manifold, loops that cannot
// close, a step far too large, a NaN in a force, and a driver that pulls a mechanism apart.
// The benchmark problems (singular four-bars, Bricard's redundancy, Andrews, the stiff flyball,
// the 2000 s pendulum) are hard cases too; they live with their references in
// tests/benchmarks/test_iftomm.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "dynamics/constraints.hpp"
#include "dynamics/effects.hpp"
#include "parse/scene_yaml.hpp"
#include "sim/simulation.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;

Scene base_scene(double duration) {
  Scene s;
  s.file = s.name = "hard";
  s.duration = duration;
  s.gravity = Vec3(0, 0, -9.81);
  s.effects = std::vector<std::string>{"gravity"};
  s.outputs.every = 0.01;
  return s;
}

struct Recorder : OutputSink {
  std::vector<double> t;
  std::vector<VecX> q, v;
  void sample(double tt, const VecX& qq, const VecX& vv, const VecX&) override {
    t.push_back(tt);
    q.push_back(qq);
    v.push_back(vv);
  }
};

// A vertical chain of five 1 m links hanging from the ground (revolute joints about y), masses
// from `masses` top to bottom, released from 60° at the top joint.
std::string chain(const std::vector<double>& masses) {
  std::ostringstream x;
  x << "  <link name=\"ground\"/>\n";
  for (size_t k = 0; k < masses.size(); ++k) {
    const double m = masses[k], I = m / 12.0;
    x << "  <link name=\"l" << k << "\"><inertial><origin xyz=\"0 0 -0.5\"/><mass value=\"" << m << "\"/><inertia ixx=\"" << I
      << "\" ixy=\"0\" ixz=\"0\" iyy=\"" << I << "\" iyz=\"0\" izz=\"" << 1e-3 * m << "\"/></inertial></link>\n";
    x << "  <joint name=\"j" << k << "\" type=\"continuous\"><parent link=\"" << (k == 0 ? std::string("ground") : "l" + std::to_string(k - 1))
      << "\"/><child link=\"l" << k << "\"/><origin xyz=\"0 0 " << (k == 0 ? 0.0 : -1.0) << "\"/><axis xyz=\"0 1 0\"/></joint>\n";
  }
  return test::robot(x.str());
}

// Mass ratios of 1e8 along one chain: the KKT matrix's diagonal spans eight decades. The run must
// keep every constraint within the projection tolerance, conserve energy to what the integrator
// tolerance promises, and agree with a run at a 1000× tighter tolerance.
void extreme_mass_chain(const std::vector<double>& masses, double duration) {
  const Model m = test::build(chain(masses));
  auto run = [&](double tol) {
    Scene s = base_scene(duration);
    s.initial["j0"].position = M_PI / 3;
    s.solver.tolerance = tol;
    s.solver.projection_tolerance = 1e-10;
    Simulation sim(m, s);
    State st = sim.initial_state();
    Recorder rec;
    const RunResult r = sim.run(st, {&rec});
    return std::make_pair(r, rec);
  };
  const auto [r, rec] = run(1e-8);
  const auto [ref, rec_ref] = run(1e-11);
  std::cout << "steps " << r.stats.steps << " (reference " << ref.stats.steps << "), rejected " << r.stats.rejected_steps << "\n";
  ASSERT_TRUE(r.ok) << r.failure;
  ASSERT_TRUE(ref.ok) << ref.failure;
  // π is enforced after every accepted step, to the tolerance or (mass ratios of 1e8 condition
  // Φ_q M⁻¹ Φ_qᵀ badly) to the rounding floor of the state, which on this 1 m chain is ~1e-14.
  EXPECT_LE(r.stats.max_position_violation, 1e-10 + 1e-13);
  // Only gravity acts: energy is conserved. dopri5 at rtol = atol = 1e-8 over ~300 steps keeps the
  // relative drift near 1e-7 of the energy scale; 1e-5 leaves room for the mass range, far below
  // what a wrong gyroscopic or constraint term would give (order 1).
  ASSERT_TRUE(r.stats.energy_tracked);
  double scale = 0.0;
  for (double mk : masses) scale += mk * 9.81;  // m g · 1 m per link
  EXPECT_LE(r.stats.max_energy_drift, 1e-5 * scale);
  // Against the tighter run: the positions of every link frame agree to the looser run's error,
  // which dopri5's error control keeps near 1e-8 per unit time ⇒ 1e-5 m over ≤ 2 s with the
  // chain's chaotic amplification budgeted by a factor 1e3.
  ASSERT_EQ(rec.t.size(), rec_ref.t.size());
  double worst = 0.0;
  for (size_t i = 0; i < rec.t.size(); ++i)
    for (int b = 0; b < m.nb(); ++b)
      worst = std::max(worst, (body_position(rec.q[i], b) - body_position(rec_ref.q[i], b)).norm());
  EXPECT_LE(worst, 1e-5) << "largest position difference against the 1e-11 run";
}

TEST(HardCases, ExtremeMassRatioHeavyOnTop) { extreme_mass_chain({1e4, 1e2, 1.0, 1e-2, 1e-4}, 2.0); }
// Light links carrying the heavy ones: the 1e-4 kg top link under ~1e5 N of tension has a
// transverse mode near √(T/(m L)) ≈ 3e4 rad/s, a physical stiffness that bounds dopri5's step
// (about 10 000 steps per simulated second): 0.1 s keeps the test fast and still spans
// hundreds of periods of that mode.
TEST(HardCases, ExtremeMassRatioLightOnTop) { extreme_mass_chain({1e-4, 1e-2, 1.0, 1e2, 1e4}, 0.1); }

// A symmetric top on a spherical joint at the origin, tilted 30°, spinning at 100 rad/s about its
// axis with no initial precession. Exact invariants: the energy, the angular momentum about the
// vertical through the pivot (gravity's moment is horizontal) and the spin component I₃ω₃ (a
// symmetric body). The mean precession rate of a fast top is m g l / (I₃ ω₃) to first order in
// ε = m g l I₁ / (I₃ ω₃)² (here 2.5e-3).
TEST(HardCases, FastSpinningTopKeepsItsInvariants) {
  const double m = 1.0, l = 0.1, I1 = 0.01, I3 = 0.02, w3 = 100.0, tilt = M_PI / 6;
  std::ostringstream x;
  x << "  <link name=\"ground\"/>\n"
    << "  <link name=\"top\"><inertial><origin xyz=\"0 0 " << l << "\"/><mass value=\"" << m << "\"/><inertia ixx=\"" << I1
    << "\" ixy=\"0\" ixz=\"0\" iyy=\"" << I1 << "\" iyz=\"0\" izz=\"" << I3 << "\"/></inertial></link>\n"
    << "  <joint name=\"free\" type=\"floating\"><parent link=\"ground\"/><child link=\"top\"/><origin rpy=\"" << tilt
    << " 0 0\"/></joint>\n"
    << "  <loop name=\"pivot\" type=\"spherical\"><predecessor link=\"ground\"/><successor link=\"top\"/></loop>\n";
  const Model model = test::build(test::robot(x.str()));
  Scene s = base_scene(2.0);
  s.solver.tolerance = 1e-10;
  s.solver.projection_tolerance = 1e-12;
  Simulation sim(model, s);
  State st = sim.initial_state();
  st.v.setZero();
  st.v(5) = w3;  // ω' along the body's symmetry axis; the COM on that axis stays still
  Recorder rec;
  const RunResult r = sim.run(st, {&rec});
  ASSERT_TRUE(r.ok) << r.failure;
  auto invariants = [&](const VecX& q, const VecX& v) {
    const Transform X = body_pose(q, 0);
    const Vec3 w = v.segment<3>(3), rdot = v.segment<3>(0);
    const Vec3 L = X.R * (model.bodies[0].inertia * w) + m * X.p.cross(rdot);  // about the pivot
    const double E = 0.5 * m * rdot.squaredNorm() + 0.5 * w.dot(model.bodies[0].inertia * w) + m * 9.81 * X.p.z();
    return std::array<double, 3>{E, L.z(), I3 * w.z()};
  };
  const auto first = invariants(rec.q.front(), rec.v.front());
  double dE = 0, dLz = 0, dL3 = 0;
  for (size_t i = 0; i < rec.t.size(); ++i) {
    const auto now = invariants(rec.q[i], rec.v[i]);
    dE = std::max(dE, std::abs(now[0] - first[0]));
    dLz = std::max(dLz, std::abs(now[1] - first[1]));
    dL3 = std::max(dL3, std::abs(now[2] - first[2]));
  }
  // Scales: E ≈ ½ I₃ ω₃² = 100 J, L ≈ I₃ ω₃ = 2 N·m·s. At rtol 1e-10 over ~10⁴ steps the drift is
  // ~1e-7 relative; 1e-6 relative is far below a missing or wrong gyroscopic term (order 1).
  EXPECT_LE(dE, 1e-6 * 100.0);
  EXPECT_LE(dLz, 1e-6 * 2.0);
  EXPECT_LE(dL3, 1e-6 * 2.0);
  // Mean precession: the azimuth of the symmetry axis over 2 s (about 64 nutation cycles at the
  // nutation frequency I₃ω₃/I₁ = 200 rad/s), against m g l /(I₃ ω₃) within 2 % (the first-order
  // theory's error is O(ε) = 0.25 %, the incomplete last nutation cycle under 1 %).
  auto azimuth = [&](const VecX& q) {
    const Vec3 axis = body_pose(q, 0).R.col(2);
    return std::atan2(axis.y(), axis.x());
  };
  double unwrapped = 0.0, previous = azimuth(rec.q.front());
  for (size_t i = 1; i < rec.q.size(); ++i) {
    const double a = azimuth(rec.q[i]);
    unwrapped += std::remainder(a - previous, 2 * M_PI);
    previous = a;
  }
  const double rate = unwrapped / rec.t.back(), expected = m * 9.81 * l / (I3 * w3);
  EXPECT_NEAR(std::abs(rate), expected, 0.02 * expected) << "mean precession rate " << rate << " rad/s";
}

// A loop whose link lengths cannot close: assembly fails with an input error naming the worst
// row, never a crash or a silent wrong pose.
TEST(HardCases, UnassemblableLoopNamesTheWorstConstraint) {
  // Cranks 1 m at x = 0 and x = 4, a 1 m coupler: the tips are at least 2 m apart, the coupler
  // cannot span them.
  const std::string xml = test::robot(
      "  <link name=\"ground\"/>\n" + test::massive_link("a") + test::massive_link("b") + test::massive_link("c") +
      "  <joint name=\"ja\" type=\"revolute\"><parent link=\"ground\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/>"
      "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>\n"
      "  <joint name=\"jb\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><origin xyz=\"0 1 0\"/><axis xyz=\"0 0 1\"/>"
      "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>\n"
      "  <joint name=\"jc\" type=\"revolute\"><parent link=\"ground\"/><child link=\"c\"/><origin xyz=\"4 0 0\"/><axis xyz=\"0 0 1\"/>"
      "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>\n"
      "  <loop name=\"close\" type=\"spherical\"><predecessor link=\"b\"><origin xyz=\"1 0 0\"/></predecessor>"
      "<successor link=\"c\"><origin xyz=\"0 1 0\"/></successor></loop>\n");
  const Model m = test::build(xml);
  Scene s = base_scene(1.0);
  s.effects = std::vector<std::string>{};
  Simulation sim(m, s);
  try {
    sim.initial_state();
    FAIL() << "a loop that cannot close was assembled";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot be assembled"), std::string::npos) << what;
    // Assembly closes the loops in joint space first, where the tree joints hold exactly: the row
    // left open is the loop's, named with its equation, never a tree joint's.
    EXPECT_NE(what.find("loop 'close' row '"), std::string::npos) << what;
    EXPECT_EQ(what.find("joint 'j"), std::string::npos) << what;
    EXPECT_NE(what.find("stays violated by"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
  }
}

// The scene's initial state closes every loop to assembly's own tolerance, min(1e-12, projection
// tolerance) per row (max norm; metre-sized rows have a rounding floor far below it), and the run
// from there keeps π within the projection tolerance after every step.
void expect_assembles_and_runs(const Model& m, const Scene& s) {
  Simulation sim(m, s);
  State st = sim.initial_state();
  ConstraintWorkspace ws(m);
  VecX phi;
  evaluate_constraints(m, st.q, ws, phi, nullptr);
  EXPECT_LE(phi.cwiseAbs().maxCoeff(), 1e-12);
  const RunResult r = sim.run(st, {});
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LE(r.stats.max_position_violation, 1.01 * s.solver.projection_tolerance);
}

// Starting far from the manifold: Drake's four-bar is a straight line at its zero pose (loops
// open by metres). Assembly must close it; the run that follows keeps π within tolerance.
TEST(HardCases, FarFromTheManifoldAssemblesAndRuns) {
  LOOPSIM_REQUIRE_SHARED("external-urdf/drake_four_bar_loop_joint.urdf");
  Diagnostics d;
  const Model m = load_model(test::shared_dir() + "/external-urdf/drake_four_bar_loop_joint.urdf", {}, d);
  expect_assembles_and_runs(m, base_scene(1.0));
}

// A leg whose two long rods must swing into place: a crank on the ground at the origin carries two
// couplers on its tip; rods of 2.5 m pinned on the ground at x = ±3 close on the couplers' tips.
// In the file's zero pose every link points along +x (the crank along +y), so the rods' tips are
// 4.6 m and 1.5 m from where they must be, and the right rod must turn by about 150°. DOF 1.
// Assembly must close both loops from there (each phase of assembly.cpp alone does), and the run
// that follows stay on the manifold.
TEST(HardCases, LegWithLongRodsSwingsIntoPlace) {
  auto pin = [](const std::string& name, const std::string& parent, const std::string& child, const std::string& xyz) {
    return "  <joint name=\"" + name + "\" type=\"continuous\"><parent link=\"" + parent + "\"/><child link=\"" + child +
           "\"/><origin xyz=\"" + xyz + "\"/><axis xyz=\"0 0 1\"/></joint>\n";
  };
  auto loop = [](const std::string& name, const std::string& pred, const std::string& succ) {
    return "  <loop name=\"" + name + "\" type=\"revolute\"><predecessor link=\"" + pred +
           "\"><origin xyz=\"1 0 0\"/></predecessor><successor link=\"" + succ +
           "\"><origin xyz=\"2.5 0 0\"/></successor><axis xyz=\"0 0 1\"/></loop>\n";
  };
  const std::string xml = test::robot(
      "  <link name=\"ground\"/>\n" + test::massive_link("crank") + test::massive_link("b") + test::massive_link("c") +
      test::massive_link("rod_r") + test::massive_link("rod_s") + pin("hip", "ground", "crank", "0 0 0") +
      pin("knee_b", "crank", "b", "0 1 0") + pin("knee_c", "crank", "c", "0 1 0") + pin("pin_r", "ground", "rod_r", "3 0 0") +
      pin("pin_s", "ground", "rod_s", "-3 0 0") + loop("close_r", "b", "rod_r") + loop("close_s", "c", "rod_s"));
  const Model m = test::build(xml);
  Scene s = base_scene(0.5);
  s.gravity = Vec3(0, -9.81, 0);
  expect_assembles_and_runs(m, s);
}

std::string pendulum_xml() {
  return test::robot("  <link name=\"ground\"/>\n" + test::massive_link("bob") +
                     "  <joint name=\"pin\" type=\"continuous\"><parent link=\"ground\"/><child link=\"bob\"/>"
                     "<axis xyz=\"0 1 0\"/></joint>\n"
                     "  <joint name=\"weld\" type=\"fixed\"><parent link=\"bob\"/><child link=\"tip\"/><origin xyz=\"1 0 0\"/></joint>\n"
                     "  <link name=\"tip\"><inertial><mass value=\"1\"/><inertia ixx=\"1e-3\" ixy=\"0\" ixz=\"0\" iyy=\"1e-3\" iyz=\"0\" izz=\"1e-3\"/></inertial></link>\n");
}

// A NaN in a force (here a load whose effort is not a number, which the scene parser would
// reject, put in through the API): the run stops with a one-line failure that names the time;
// it does not loop, crash or report success.
TEST(HardCases, NaNInAForceStopsWithAClearFailure) {
  const Model m = test::build(pendulum_xml());
  Scene s = base_scene(1.0);
  LoadSpec l;
  l.joint = "pin";
  l.table = {{0.0, 0.0}, {0.5, 0.0}, {0.6, std::numeric_limits<double>::quiet_NaN()}};
  s.loads.push_back(l);
  Simulation sim(m, s);
  State st = sim.initial_state();
  Recorder rec;
  const RunResult r = sim.run(st, {&rec});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("t = "), std::string::npos) << r.failure;
  EXPECT_EQ(r.failure.find('\n'), std::string::npos) << r.failure;
  // It stopped where the NaN starts (after 0.5 s) and not before; the samples so far are finite.
  EXPECT_GT(r.t_end, 0.5 - 1e-9);
  EXPECT_LT(r.t_end, 0.6 + 1e-9);
  for (const VecX& q : rec.q) EXPECT_TRUE(q.allFinite());
}

// A step far too large for the dynamics. On a spring-mass slider (ω = 10 rad/s) rk4 with h = 0.5 s
// is outside its stability region (|hω| = 5 > 2.83): the amplitude grows every step until the
// state overflows. The run must stop with a one-line failure naming the time, not return a
// non-finite state as a success. On a pendulum the same step is inaccurate but the projections
// keep it on the manifold: it finishes with π within the tolerance.
TEST(HardCases, TooLargeAStepFailsClearly) {
  Diagnostics d;
  const Model m = load_model(test::data("spring_slider.urdf"), {}, d);
  Scene s = base_scene(2000.0);
  s.effects = std::vector<std::string>{"springs"};
  s.initial["slide"].position = 0.1;
  s.solver.integrator = IntegratorKind::Rk4;
  s.solver.step = 0.5;
  Simulation sim(m, s);
  State st = sim.initial_state();
  Recorder rec;
  const RunResult r = sim.run(st, {&rec});
  ASSERT_FALSE(r.ok) << "an unstable step finished";
  std::cout << r.failure << "\n";
  EXPECT_NE(r.failure.find("t = "), std::string::npos) << r.failure;
  EXPECT_EQ(r.failure.find('\n'), std::string::npos) << r.failure;
  EXPECT_LT(r.t_end, 2000.0);
  for (const VecX& q : rec.q) EXPECT_TRUE(q.allFinite()) << "a non-finite sample was written";
}

TEST(HardCases, TooLargeAStepOnAPendulumStaysOnTheManifold) {
  const Model m = test::build(pendulum_xml());
  Scene s = base_scene(20.0);
  s.initial["pin"].position = 1.5;
  s.solver.integrator = IntegratorKind::Rk4;
  s.solver.step = 0.5;
  Simulation sim(m, s);
  State st = sim.initial_state();
  const RunResult r = sim.run(st, {});
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_TRUE(st.q.allFinite() && st.v.allFinite());
  // Positions enforce every row: π ≤ tolerance (+ a rounding floor far below it on metre-sized models).
  EXPECT_LE(r.stats.max_position_violation, 1.01 * s.solver.projection_tolerance);
}

// A driver that pulls the mechanism apart: the vehicle's rack pushed 0.4 m, far past where the
// tie rods can follow. The run fails (exit code 1) with the time and the constraint that cannot
// be met, and channels.csv keeps valid rows up to that time.
TEST(HardCases, RackPushedPastTheLinkageFailsWithTimeAndConstraint) {
  const fs::path out = fs::temp_directory_path() / ("loopsim_rack_" + std::to_string(::getpid()));
 const auto r = test::run_cli("run " + test::models("scenes/jturn.yaml") + " --quiet --out " + out.string() +
                               " --set duration=1.5 --set render.enabled=false --set outputs.bodies=[]"
                               " --set 'steering.handwheel_deg=[[0,0],[0.2,0],[1.2,-10000]]'");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("t = "), std::string::npos) << r.err;
  EXPECT_TRUE(r.err.find("loop '") != std::string::npos || r.err.find("driver '") != std::string::npos) << r.err;
  // The message says what is wrong: the mechanism driven to the limit of its reach (a singular
  // pose it cannot pass), not a tolerance below rounding.
  EXPECT_NE(r.err.find("limit of its reach"), std::string::npos) << r.err;
  std::ifstream csv(out / "channels.csv");
  std::string header, line;
  ASSERT_TRUE(std::getline(csv, header));
  const auto columns = std::count(header.begin(), header.end(), ',') + 1;
  int rows = 0;
  while (std::getline(csv, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ',') + 1, columns) << "row " << rows;
    ++rows;
  }
  EXPECT_GT(rows, 20) << "the rows before the failure are kept";
  fs::remove_all(out);
}

}  // namespace
}  // namespace loopsim
