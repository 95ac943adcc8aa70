// The J-turn (models/scenes/jturn.yaml) held to what a vehicle engineer checks by hand: the ISO
// 8855 signs and their mirror symmetry, mlp = lp, the constraint report, the static equilibrium
// against statics and the data sheet, the steady state against a linear bicycle model built from
// the same model, the steering linkage gain against the model's kinematics, and a neutral straight
// run. All in-process, on shortened scenes (the steer starts at 0.5 s instead of 2.0 s: the run
// starts from the static equilibrium and needs no settling time), without frames or body CSVs.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "dynamics/body_points.hpp"
#include "dynamics/constraints.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/kinematics.hpp"
#include "model/state.hpp"
#include "parse/scene_yaml.hpp"
#include "parse/urdf.hpp"
#include "sim/simulation.hpp"
#include "solver/assembly.hpp"
#include "solver/dynamics.hpp"
#include "solver/equilibrium.hpp"
#include "test_util.hpp"
#include "vehicle/kc_rig.hpp"
#include "vehicle/tires.hpp"
#include "vehicle/vehicle_channels.hpp"
#include "vehicle/vehicle_control.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = 180.0 / M_PI;
const char* const kWheels[4] = {"fl", "fr", "rl", "rr"};

// The J-turn's own 0.2 s ramp to ±45° of handwheel, started at 0.5 s.
std::string steer_table(double handwheel_deg) {
  std::ostringstream s;
  s << "steering.handwheel_deg=[[0,0],[0.5,0],[0.7," << handwheel_deg << "]]";
  return s.str();
}

// The scene with overrides, its model, simulation and channels; `state` is the initial state,
// and the final state after run().
struct JTurn {
  std::unique_ptr<Scene> scene;
  std::unique_ptr<Model> model;
  std::unique_ptr<Simulation> sim;
  std::unique_ptr<VehicleChannels> channels;
  std::string csv;
  State state;
  VecX q0;  // the initial positions (state.q before run())
  RunResult result;
  ChassisRef chassis;

  JTurn(const JTurn&) = delete;
  JTurn() = default;
  ~JTurn() {
    channels.reset();  // closes the CSV
    std::error_code ec;
    if (!csv.empty()) fs::remove(csv, ec);
  }

  // One channel row at the current state (time t), and a column of it.
  std::vector<double> row(double t) { return channels->evaluate(t, state.q, state.v, state.z); }
  static double at(const std::vector<double>& row, const std::string& name) {
    const auto& cols = VehicleChannels::columns();
    const auto it = std::find(cols.begin(), cols.end(), name);
    EXPECT_NE(it, cols.end()) << name;
    return row[it - cols.begin()];
  }
  // Mean of a recorded channel over [t0, t1].
  double mean(const std::string& name, double t0, double t1) const {
    const auto t = channels->column("t"), y = channels->column(name);
    double sum = 0;
    int n = 0;
    for (size_t k = 0; k < t.size(); ++k)
      if (t[k] >= t0 - 1e-9 && t[k] <= t1 + 1e-9) sum += y[k], ++n;
    EXPECT_GT(n, 0) << name;
    return sum / n;
  }
  double max_abs(const std::string& name) const {
    double m = 0;
    for (double y : channels->column(name)) m = std::max(m, std::abs(y));
    return m;
  }
  int tire(const std::string& name) const {
    for (int k = 0; k < static_cast<int>(model->tires.size()); ++k)
      if (model->tires[k].name == name) return k;
    ADD_FAILURE() << "no tyre " << name;
    return 0;
  }
  Transform chassis_frame(const VecX& q) const { return body_pose(q, chassis.body) * chassis.X_BC; }
  // Road-wheel steer angle (rad, + left) of tyre k relative to the chassis: the heading of its
  // spin axis a in the chassis frame, atan2(−a_x, a_y) — the same heading (a × n) the tyre's slip
  // angle is measured from, and independent of camber.
  double steer(const VecX& q, int k) const {
    const Vec3 a = chassis_frame(q).R.transpose() * (body_pose(q, model->tires[k].body).R * model->tires[k].axis);
    return std::atan2(-a.x(), a.y());
  }
  double total_mass() const {
    double m = 0;
    for (const Body& b : model->bodies) m += b.mass;
    return m;
  }
  // The total COM, in the chassis frame C.
  Vec3 com_in_chassis(const VecX& q) const {
    Vec3 mr = Vec3::Zero();
    for (int b = 0; b < model->nb(); ++b) mr += model->bodies[b].mass * body_position(q, b);
    const Transform X = chassis_frame(q);
    return X.R.transpose() * (mr / total_mass() - X.p);
  }
  Vec3 wheel_centre_in_chassis(const VecX& q, int k) const {
    const Transform X = chassis_frame(q);
    return X.R.transpose() * (body_pose(q, model->tires[k].body) * model->tires[k].center - X.p);
  }
};

std::unique_ptr<JTurn> jturn(std::vector<std::string> sets, bool run = true, const char* scene = "scenes/jturn.yaml") {
  static std::atomic<int> counter{0};
  auto j = std::make_unique<JTurn>();
  sets.push_back("outputs.bodies=[]");
  sets.push_back("render.enabled=false");
  j->scene = std::make_unique<Scene>(parse_scene_file(test::models(scene), sets));
  Diagnostics d;
  j->model = std::make_unique<Model>(load_model(j->scene->model, [] {
    UrdfOptions o;
    o.resolve_meshes = false;
    return o;
  }(), d));
  j->sim = std::make_unique<Simulation>(*j->model, *j->scene);
  j->chassis = make_chassis_ref(*j->model, *j->scene, {}, "test");
  j->state = j->sim->initial_state();
  j->q0 = j->state.q;
  j->csv = (fs::temp_directory_path() /
            ("loopsim_test_jturn_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".csv"))
               .string();
  j->channels = std::make_unique<VehicleChannels>(*j->sim, j->csv);
  if (run) {
    j->result = j->sim->run(j->state, {j->channels.get()});
    EXPECT_TRUE(j->result.ok) << j->result.failure;
  }
  return j;
}

// ---------------------------------------------------------------------------------------------
// 1. Sign conventions (ISO 8855, vehicle-data §1): a left steer (handwheel > 0) gives r > 0, a_y > 0
// and roll > 0 (right side down, outward); a right steer the mirror image.
TEST(JTurn, SignsFollowIso8855AndTheRightSteerMirrorsTheLeft) {
  const double T = 3.0;
  auto left = jturn({"duration=3.0", steer_table(45)});
  auto right = jturn({"duration=3.0", steer_table(-45)});
  auto none = jturn({"duration=3.0", "steering.handwheel_deg=[[0,0]]"});
  ASSERT_TRUE(left->result.ok && right->result.ok && none->result.ok);

  // Steady state: the mean over the last 0.5 s (1.8 s after the ramp; the yaw response time is
  // 0.15 s and the roll peak passes at 0.77 s after t50, ISO 7401 metrics of the full scene).
  auto ss = [&](const JTurn& j, const char* c) { return j.mean(c, T - 0.5, T); };
  for (const char* c : {"yaw_rate_deg_s", "lateral_acceleration_m_s2", "roll_deg"}) {
    EXPECT_GT(ss(*left, c), 0.0) << c << ": a left steer must give a positive value";
    EXPECT_LT(ss(*right, c), 0.0) << c << ": a right steer must give a negative value";
  }
  // The rack: vehicle-data §7, "45° handwheel → rack −10.31 mm" (rounded to 0.005 mm).
  EXPECT_NEAR(ss(*left, "rack_m"), -0.01031, 0.005e-3);
  EXPECT_NEAR(ss(*right, "rack_m"), 0.01031, 0.005e-3);

  // The same signs from the geometry of the final state, independent of the channel formulas:
  // the heading turned left, the car moved to the left, and its left side rides higher than its
  // right (points ±0.75 m on the chassis y axis).
  for (const auto* j : {left.get(), right.get()}) {
    const double s = j == left.get() ? 1.0 : -1.0;
    const Vec3 h = chassis_heading(j->chassis, j->state.q);
    const Transform X = j->chassis_frame(j->state.q);
    EXPECT_GT(s * std::atan2(h.y(), h.x()), 0.0) << "heading";
    EXPECT_GT(s * body_position(j->state.q, j->chassis.body).y(), 0.0) << "lateral position";
    EXPECT_GT(s * ((X * Vec3(0, 0.75, 0)).z() - (X * Vec3(0, -0.75, 0)).z()), 0.0) << "right side down in a left turn";
  }
  // Per tyre (ISO: F_y = −C α): in the left turn every tyre pushes left with a negative slip
  // angle, and the outer (right) tyres carry more load than the inner ones.
  for (const char* w : kWheels) {
    EXPECT_GT(ss(*left, (std::string("fy_") + w + "_n").c_str()), 0.0) << w;
    EXPECT_LT(ss(*left, (std::string("slip_angle_") + w + "_deg").c_str()), 0.0) << w;
    EXPECT_LT(ss(*right, (std::string("fy_") + w + "_n").c_str()), 0.0) << w;
  }
  EXPECT_GT(ss(*left, "fz_fr_n"), ss(*left, "fz_fl_n"));
  EXPECT_GT(ss(*left, "fz_rr_n"), ss(*left, "fz_rl_n"));

  // Mirror symmetry. The car is not exactly symmetric: the chassis COM sits at y = −0.001 m
  // (data §2), which leaves the right tyres 9–11 N heavier, a static roll of 0.007° and, with the
  // static toe-out, a net side force of −6.5 N (test StraightRunIsNeutral). The unsteered run
  // shows that asymmetry alone, x_N. If the response to it did not depend on the operating point,
  // x_L + x_R = 2 x_N exactly (superposition); at 0.6 g the tyres are well into their nonlinear
  // range (slip 1.7–2.3°, loads shifted by 1 700 N), which changes the gain of the asymmetry by a
  // fraction: allowed ±50 % of 2 x_N, with the sign of x_N. Measured (x_L + x_R)/(2 x_N): yaw
  // rate 1.25, lateral acceleration 1.23, roll 0.92 (the left/right magnitudes differ by 0.18 %,
  // 0.18 % and 0.38 %).
  for (const char* c : {"yaw_rate_deg_s", "lateral_acceleration_m_s2", "roll_deg"}) {
    const double L = ss(*left, c), R = ss(*right, c), N = ss(*none, c);
    std::cout << "[ mirror ] " << c << ": left " << L << ", right " << R << ", left + right " << L + R
              << ", unsteered " << N << " (ratio " << (L + R) / (2 * N) << ")\n";
    EXPECT_GT((L + R) * N, 0.0) << c << ": the mirror asymmetry must have the sign of the car's own asymmetry";
    EXPECT_LE(std::abs(L + R - 2 * N), 0.5 * std::abs(2 * N)) << c;
  }
}

// ---------------------------------------------------------------------------------------------
// 2. mlp and lp give the same channels (the paper: "identical").
TEST(JTurn, MlpAndLpGiveTheSameChannels) {
  auto mlp = jturn({"duration=3.0", steer_table(45), "solver.method=mlp"});
  auto lp = jturn({"duration=3.0", steer_table(45), "solver.method=lp"});
  ASSERT_TRUE(mlp->result.ok && lp->result.ok);
  // The two iterations are the same Newton step written two ways: mlp solves
  // K [δx; λ⁺] = −[M d; Φ], lp solves K [δx'; δλ] = −[M d + Φ_qᵀλ; Φ] with λ⁺ = λ + δλ, and
  // subtracting gives δx' = δx in exact arithmetic. Both stop on the same π test, so they take
  // the same iterations and the integrator the same steps; only rounding differs.
  const RunStats &a = mlp->result.stats, &b = lp->result.stats;
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.rejected_steps, b.rejected_steps);
  EXPECT_EQ(a.position_iterations, b.position_iterations);
  EXPECT_EQ(a.velocity_iterations, b.velocity_iterations);
  // Tolerance: each method delivers states within π ≤ projection_tolerance (1e-8, m and rad) of
  // the manifold, two orders below the integrator's per-step allowance rtol = atol = 1e-6; with
  // the same steps, the two trajectories cannot then differ by more than the integrator's
  // tolerance relative to each channel's scale (its largest magnitude; atol for a channel that is
  // zero throughout). Measured: at most 5e-12 of the scale (rack_m; 1.8e-12 for the slip angles,
  // 5e-9 N on the tyre forces) — rounding, as the identity above says.
  const double rtol = mlp->scene->solver.tolerance;
  double worst_rel = 0;
  std::string worst_col;
  for (const std::string& c : VehicleChannels::columns()) {
    const auto x = mlp->channels->column(c), y = lp->channels->column(c);
    ASSERT_EQ(x.size(), y.size()) << c;
    const double scale = mlp->max_abs(c);
    const double tol = scale > 0 ? rtol * scale : rtol;
    double worst = 0;
    for (size_t k = 0; k < x.size(); ++k) worst = std::max(worst, std::abs(x[k] - y[k]));
    EXPECT_LE(worst, tol) << c;
    if (scale > 0 && worst / scale > worst_rel) worst_rel = worst / scale, worst_col = c;
  }
  std::cout << "[ mlp-lp ] largest channel difference " << worst_rel << " of its scale (" << worst_col << ")\n";
  ::testing::Test::RecordProperty("mlp_lp_max_relative_difference", std::to_string(worst_rel));
}

// ---------------------------------------------------------------------------------------------
// 3. Constraint report of the J-turn as shipped (6 s, mlp, dopri5 at 1e-6, projection 1e-8).
TEST(JTurn, ConstraintReportHoldsTheProjectionTolerance) {
  auto j = jturn({});
  ASSERT_TRUE(j->result.ok);
  const RunStats& st = j->result.stats;
  const double tol = j->scene->solver.projection_tolerance;
  std::cout << "[ report ] " << st.steps << " steps, " << st.position_projections << " projections, "
            << st.position_iterations << " position + " << st.velocity_iterations << " velocity iterations, max pi "
            << st.max_position_violation << " (positions), " << st.max_velocity_violation << " (velocities)\n";
  // π after every step's projection, and at t = 0, is at most the tolerance the projection stops at.
  EXPECT_LE(st.max_position_violation, tol);
  EXPECT_LE(st.max_velocity_violation, tol);
  // Every accepted step was projected, and the car never passes a singular pose: no row released.
  EXPECT_EQ(st.position_projections, st.steps);
  EXPECT_EQ(st.singular_steps, 0);
  EXPECT_GT(st.projection_iterations, 0) << "a 6 s run with a steering ramp that needs no correction at all is not believable";
  // Independently of the counters: Φ(q, T) and Φ_q v − ν at the final state.
  ConstraintWorkspace ws(*j->model);
  set_driver_motion(j->sim->effects(), j->result.t_end, ws);
  VecX phi, nu;
  RowSparse J = make_constraint_jacobian(*j->model);
  evaluate_constraints(*j->model, j->state.q, ws, phi, &J);
  evaluate_velocity_rhs(*j->model, ws, nu);
  EXPECT_LE(phi.cwiseAbs().sum(), tol);
  EXPECT_LE((J * j->state.v - nu).cwiseAbs().sum(), tol);
}

// ---------------------------------------------------------------------------------------------
// 4. Static equilibrium (initial_state() with equilibrium.enabled): the wheel loads carry the weight.
TEST(JTurn, StaticEquilibriumCarriesTheWeight) {
  auto j = jturn({}, false);
  const Model& m = *j->model;
  ASSERT_TRUE(j->sim->equilibrium() && j->sim->equilibrium()->converged);
  const EquilibriumResult& eq = *j->sim->equilibrium();
  const double mass = j->total_mass(), W = mass * j->scene->gravity.norm();
  // The solver accepts a force residual ε = equilibrium.tolerance · W per coordinate (N or N·m).
  const double eps = j->scene->equilibrium.tolerance * W;
  EXPECT_LE(eq.force_residual, eps);

  const auto row = j->row(0.0);
  const VecX v0 = VecX::Zero(m.ngc());
  const Vec3 c = [&] {
    Vec3 mr = Vec3::Zero();
    for (int b = 0; b < m.nb(); ++b) mr += m.bodies[b].mass * body_position(j->state.q, b);
    return Vec3(mr / mass);
  }();
  double lever = 0;  // largest body distance from the COM
  for (int b = 0; b < m.nb(); ++b) lever = std::max(lever, (body_position(j->state.q, b) - c).norm());
  double sum = 0;
  Vec3 moment = Vec3::Zero();  // of the tyre loads about the COM
  double fz[4];
  for (int w = 0; w < 4; ++w) {
    const TireContact tc = tire_contact(m, *j->sim->effects().tires, j->tire(kWheels[w]), j->state.q, v0, 0.0);
    fz[w] = JTurn::at(row, std::string("fz_") + kWheels[w] + "_n");
    // The channel at t = 0 (at speed: the tyre damping sees no vertical velocity) is the static load.
    EXPECT_NEAR(fz[w], tc.fz, 1e-9 * W) << kWheels[w];
    sum += tc.fz;
    moment += (tc.point - c).cross(Vec3(0, 0, tc.fz));
  }
  // Statics of the whole car: the constraint forces are internal (every row is invariant under a
  // rigid motion of all bodies), and the held chassis x, y and yaw of the solve act horizontally
  // and about z, so Σ F_z − W is the sum of the bodies' z residuals, at most nb·ε, and a
  // horizontal component of the loads' moment about the COM at most nb·ε·(2 + 2·lever) (force
  // residuals ε at up to `lever` from the COM, moment residuals ε). Measured: Σ F_z − W = 2e-11 N,
  // moments 2e-11 N·m (the solve converged to a residual of 1.2e-11 N).
  std::cout << "[ static ] loads fl " << fz[0] << ", fr " << fz[1] << ", rl " << fz[2] << ", rr " << fz[3]
            << " N; sum " << sum << " N, weight " << W << " N (" << m.nb() << " bodies, " << mass
            << " kg); equilibrium residual " << eq.force_residual << " N after " << eq.iterations << " Newton steps\n";
  EXPECT_NEAR(sum, W, m.nb() * eps);
  EXPECT_LE(std::abs(moment.x()), m.nb() * eps * (2 + 2 * lever));
  EXPECT_LE(std::abs(moment.y()), m.nb() * eps * (2 + 2 * lever));

  // Against the data sheet (vehicle-data §2: "front ≈ 4240 N, rear ≈ 4050 N per tyre"). Those
  // are corner sums: the sprung corner loads of §6 (3 556 and 3 518 N, the chassis mass split by
  // its COM) plus the full weight of every link of the corner (4 243 and 4 045 N, the loads of
  // the §8.1 cornering stiffnesses), rounded to 10 N (±5 N). What separates them from the loads
  // of this model:
  //  * the rack: the data's loads add up to 1690 kg·g, without the 5 kg rack of its own 1695 kg;
  //    its 49 N sit 93 % on the front axle (x = −0.2 m): +23 N per front tyre here;
  //  * the unsprung/sprung split: the 18-body model has massless tie rods (−11 N per front
  //    corner of the data's sum), and the statics put each link's weight where its COM is, not on
  //    its wheel (the 15.2 kg rear radius links sit 0.28 m ahead of the rear axle, the front
  //    struts hang from the chassis): the data's own COM (x = −1.338 m, front share 51.5 %)
  //    gives ≈ 20 N more per front tyre, and less per rear one, than its corner loads (51.15 %).
  // Bound: 5 + 23 + 11 + 20 ≈ 60 N per tyre (1.4 %). Measured: front mean +31 N (+23 − 11 + 20),
  // rear mean −20 N.
  const double front = (fz[0] + fz[1]) / 2, rear = (fz[2] + fz[3]) / 2;
  EXPECT_NEAR(front, 4240.0, 60.0);
  EXPECT_NEAR(rear, 4050.0, 60.0);
  // The mass data behind it: with the tie rods added back, the model's total mass and design COM
  // are the data's 1695 kg and x = −1.338 m (to their rounding, 0.5 kg and 0.5 mm).
  const double tierods = 2 * 1.13;
  const Vec3 c0 = j->com_in_chassis(forward_kinematics(m));
  EXPECT_NEAR(mass + tierods, 1695.0, 0.5);
  EXPECT_NEAR((mass * c0.x() + tierods * -0.2) / (mass + tierods), -1.338, 0.5e-3);

  // At rest in that pose with only the static effects, every body's acceleration vanishes: for a
  // residual g with |g_i| ≤ ε_s, v̇ = P M⁻¹ g (P the M-orthogonal projection onto the tangent
  // space), so ‖v̇‖_M ≤ ‖g‖_M⁻¹ ≤ ε_s·sqrt(Σ_b 3/m_b + 3/λ_min(J_b)). ε_s: the solver's reported
  // residual plus a rounding floor of 1e-12·W (forces of order W cancel in every sum). Measured
  // ‖v̇‖_M = 8e-12 against the bound 6e-6.
  const Effects rest = static_effects(j->sim->effects());
  Dynamics dyn(m, rest, LinearSolverKind::Augmented);
  std::vector<char> active(m.ncn(), 1);
  for (int r : j->sim->redundant_rows()) active[r] = 0;
  dyn.kkt().set_active_rows(active);
  VecX vdot, lambda;
  dyn.accelerations(0.0, j->state.q, v0, VecX::Zero(rest.aux_size()), vdot, lambda);
  double norm2 = 0, inv = 0, worst_lin = 0;
  for (int b = 0; b < m.nb(); ++b) {
    const Body& body = m.bodies[b];
    const Vec3 a = vdot.segment<3>(6 * b), al = vdot.segment<3>(6 * b + 3);
    norm2 += body.mass * a.squaredNorm() + al.dot(body.inertia * al);
    inv += 3 / body.mass + 3 / Eigen::SelfAdjointEigenSolver<Mat3>(body.inertia).eigenvalues().minCoeff();
    worst_lin = std::max(worst_lin, a.norm());
  }
  const double bound = (eq.force_residual + 1e-12 * W) * std::sqrt(inv);
  std::cout << "[ static ] at rest: |v_dot|_M = " << std::sqrt(norm2) << " (bound " << bound
            << "), largest body acceleration " << worst_lin << " m/s^2, chassis "
            << vdot.segment<3>(6 * j->chassis.body).norm() << " m/s^2\n";
  EXPECT_LE(std::sqrt(norm2), bound);
}

// ---------------------------------------------------------------------------------------------
// 5. Steady state at a small steer against the linear bicycle model built from the same model.
struct Steady {
  double r = 0, ay = 0, u = 0, V = 0, beta = 0;           // rad/s, m/s², m/s, m/s, rad
  double alpha_f = 0, alpha_r = 0, fy_f = 0, fy_r = 0;    // axle means of α (rad), axle sums of F_y (N)
  double mz_f = 0, mz_r = 0, delta_f = 0, delta_r = 0;    // axle sums of M_z (N·m), mean steer (rad)
  Steady operator-(const Steady& o) const {  // half the difference: the part odd in the steer
    Steady h;
    auto f = [&](double Steady::*p) { h.*p = (this->*p - o.*p) / 2; };
    for (auto p : {&Steady::r, &Steady::ay, &Steady::beta, &Steady::alpha_f, &Steady::alpha_r, &Steady::fy_f,
                   &Steady::fy_r, &Steady::mz_f, &Steady::mz_r, &Steady::delta_f, &Steady::delta_r})
      f(p);
    h.u = (u + o.u) / 2;
    h.V = (V + o.V) / 2;
    return h;
  }
};

Steady steady_state(JTurn& j) {
  const Model& m = *j.model;
  const auto row = j.row(j.result.t_end);
  Steady s;
  s.r = JTurn::at(row, "yaw_rate_deg_s") / kDeg;
  s.ay = JTurn::at(row, "lateral_acceleration_m_s2");
  s.beta = JTurn::at(row, "sideslip_deg") / kDeg;
  s.V = JTurn::at(row, "speed_m_s");
  s.u = chassis_forward_speed(j.chassis, j.state.q, j.state.v);
  for (int w = 0; w < 4; ++w) {
    const int k = j.tire(kWheels[w]);
    const TireContact c = tire_contact(m, *j.sim->effects().tires, k, j.state.q, j.state.v,
                                        tire_drive_force(j.sim->effects(), k, j.state.q, j.state.v, j.state.z));
    const bool front = w < 2;
    (front ? s.alpha_f : s.alpha_r) += JTurn::at(row, std::string("slip_angle_") + kWheels[w] + "_deg") / kDeg / 2;
    (front ? s.fy_f : s.fy_r) += JTurn::at(row, std::string("fy_") + kWheels[w] + "_n");
    (front ? s.mz_f : s.mz_r) += c.force.mz;
    (front ? s.delta_f : s.delta_r) += j.steer(j.state.q, k) / 2;
  }
  return s;
}

TEST(JTurn, SteadyStateAgreesWithTheBicycleModel) {
  // 5° of handwheel (nominally 0.31° at the road wheels) at 80 km/h: 0.07 g, slip angles ≤ 0.3°. Steered
  // both ways; half the difference of every quantity is the part odd in the steer, which removes
  // the static toe-out (±0.12°, ±235 N) and the car's asymmetry (test 1) from every measurement.
  auto left = jturn({"duration=3.0", steer_table(5)});
  auto right = jturn({"duration=3.0", steer_table(-5)});
  ASSERT_TRUE(left->result.ok && right->result.ok);
  // Steady: the yaw rate at 3 s equals its mean over [2.0, 2.5] s to 0.1 %.
  for (auto* j : {left.get(), right.get()}) {
    const double r_end = j->channels->column("yaw_rate_deg_s").back();
    EXPECT_NEAR(r_end, j->mean("yaw_rate_deg_s", 2.0, 2.5), 1e-3 * std::abs(r_end));
  }
  const Steady L = steady_state(*left), R = steady_state(*right), s = L - R;

  // Steady-state kinematics of the channels themselves: on a circle the COM acceleration is
  // ω × V, so a·y_h = r·V·cos β. Tolerance 0.1 %: what is left of the transient at 3 s (the yaw
  // rate still changes by < 0.1 %, above). Measured 1e-5.
  for (const Steady* x : {&L, &R}) EXPECT_NEAR(x->ay, x->r * x->V * std::cos(x->beta), 1e-3 * std::abs(x->ay));

  // The bicycle model's data, from the model: total mass, the total COM at the initial state,
  // the axle distances to the front and rear wheel centres (means of the two sides).
  const Model& m = *left->model;
  const VecX& q0 = left->q0;
  const double mass = left->total_mass();
  const double xc = left->com_in_chassis(q0).x();
  const double xf = (left->wheel_centre_in_chassis(q0, left->tire("fl")).x() + left->wheel_centre_in_chassis(q0, left->tire("fr")).x()) / 2;
  const double xr = (left->wheel_centre_in_chassis(q0, left->tire("rl")).x() + left->wheel_centre_in_chassis(q0, left->tire("rr")).x()) / 2;
  const double a = xf - xc, b = xc - xr, Lw = a + b;
  // Axle cornering stiffnesses from the steady state (ISO: F_y = −C α).
  const double Cf = -s.fy_f / s.alpha_f, Cr = -s.fy_r / s.alpha_r;
  ASSERT_GT(Cf, 0);
  ASSERT_GT(Cr, 0);
  const double u = s.u, g = left->scene->gravity.norm();
  const double to_deg_per_g = kDeg * g;

  // The textbook model: K = m/L (b/C_f − a/C_r), r = u δ_f / (L + K u²).
  const double K = mass / Lw * (b / Cf - a / Cr);
  const double r_plain = u * s.delta_f / (Lw + K * u * u);
  // Two effects of this car that the textbook model leaves out, both measured in the same steady
  // state (they are not in the brief's list, and together they are 12 % of r):
  //  * the tyres' aligning moments: Fiala M_z = μF_z w (1 − H)H³, a pneumatic trail t = −M_z/F_y
  //    → w/3 at small slip (75 mm front, 85 mm rear: w = 0.225, 0.255 m). The yaw-moment balance
  //    becomes (a − t_f) F_yf = (b + t_r) F_yr, so with a' = a − t_f, b' = b + t_r, L' = a' + b',
  //    K' = m/L' (b'/C_f − a'/C_r) (the slip kinematics keep a, b: α_f − α_r = L r/u − δ_f + δ_r).
  //    Alone it moves the prediction by −7.5 %.
  //  * the rear roll steer: the rear wheels steer δ_r = +0.0075° with the front's 0.245° (−3 %).
  // (The front's 0.245° is itself 22 % below handwheel/16 = 0.3125°: the front roll steer of the
  // large bump steer, data §9; δ_f is measured, so it does not enter the comparison.)
  const double tf = -s.mz_f / s.fy_f, tr = -s.mz_r / s.fy_r;
  const double a2 = a - tf, b2 = b + tr, L2 = a2 + b2;
  const double K2 = mass / L2 * (b2 / Cf - a2 / Cr);
  const double r_bicycle = u * (s.delta_f - s.delta_r) / (Lw + K2 * u * u);
  // The car's own understeer gradient, from its response to the front steer: u δ_f / r = L + K u².
  const double K_sim = (u * s.delta_f / s.r - Lw) / (u * u);

  std::cout << "[ bicycle ] m " << mass << " kg, a " << a << " m, b " << b << " m, L " << Lw << " m, u " << u
            << " m/s; C_f " << Cf << " N/rad, C_r " << Cr << " N/rad (alpha_f " << s.alpha_f * kDeg
            << " deg, alpha_r " << s.alpha_r * kDeg << " deg); delta_f " << s.delta_f * kDeg << " deg (handwheel/16 = "
            << 5.0 / 16 << "), delta_r " << s.delta_r * kDeg << " deg; trails t_f " << tf << " m, t_r " << tr << " m\n"
            << "[ bicycle ] K " << K * to_deg_per_g << " deg/g (textbook), K' " << K2 * to_deg_per_g
            << " deg/g (with the aligning moments), K from the simulated yaw rate " << K_sim * to_deg_per_g << " deg/g\n"
            << "[ bicycle ] yaw rate: simulated " << s.r * kDeg << " deg/s; textbook bicycle " << r_plain * kDeg
            << " deg/s (" << 100 * (r_plain / s.r - 1) << " %); with aligning moments and rear steer " << r_bicycle * kDeg
            << " deg/s (" << 100 * (r_bicycle / s.r - 1) << " %)\n";
  ::testing::Test::RecordProperty("understeer_gradient_textbook_deg_per_g", std::to_string(K * to_deg_per_g));
  ::testing::Test::RecordProperty("understeer_gradient_with_aligning_moments_deg_per_g", std::to_string(K2 * to_deg_per_g));
  ::testing::Test::RecordProperty("understeer_gradient_simulated_deg_per_g", std::to_string(K_sim * to_deg_per_g));

  // Tolerance 2 %. What the bicycle model still leaves out, each measured or bounded here: the
  // yaw moment of the rolling resistance differing left/right (0.01·ΔF_z ≈ 4 N per axle at
  // ±0.75 m, ≈ 6 N·m against the 860 N·m of a·F_yf: ≲ 0.7 % of r); the COM and wheel centres of
  // the initial state used for a, b (the contact points sit 2 mm behind the front centres and the
  // COM moves a few mm with roll: ≲ 0.3 %); the steer component of F_x and F_y's cos δ (< 0.01 %);
  // track-width differences of α (r·t/2u ≈ 0.1 % between inner and outer, cancelling in the
  // mean); camber (the Fiala law has no camber thrust); the residual transient (< 0.1 %, above);
  // β ≈ 0.04°, so tan β = β to 1e-7. Measured: +0.4 % (the textbook model: +12.0 %).
  EXPECT_NEAR(r_bicycle, s.r, 0.02 * s.r);
  // The small-slip premises: the tyres are near-linear, and the trails are the Fiala law's w/3
  // up to its correction in H = 1 − C_α|α|/(3μF_z) ≈ 0.97 (measured 69 mm and 81 mm: 92 % and
  // 95 % of w/3).
  for (const Steady* x : {&L, &R}) {
    EXPECT_LT(std::abs(x->alpha_f) * kDeg, 0.5);
    EXPECT_LT(std::abs(x->alpha_r) * kDeg, 0.5);
  }
  EXPECT_NEAR(tf, m.tires[left->tire("fl")].width / 3, 0.1 * m.tires[left->tire("fl")].width / 3);
  EXPECT_NEAR(tr, m.tires[left->tire("rl")].width / 3, 0.1 * m.tires[left->tire("rl")].width / 3);
}

// ---------------------------------------------------------------------------------------------
// 6. Steering linkage gain: the scene's −0.2729 °/mm (mean road-wheel angle per rack travel)
// against the model's kinematics.
TEST(JTurn, SteeringLinkageGainMatchesTheKinematics) {
  auto probe = jturn({}, false);
  const Model& m = *probe->model;
  const double gain = probe->scene->steering->linkage_gain_deg_per_mm, ratio = probe->scene->steering->ratio;
  const int fl = probe->tire("fl"), fr = probe->tire("fr"), rack = m.find_joint("steering_rack");
  ASSERT_GE(rack, 0);

  // (a) At the static ride height on the road, where the scene drives the rack from: the
  // equilibrium with a constant handwheel of rack·ratio·gain, i.e. a rack travel of exactly x.
  auto at_ride_height = [&](double x_mm, double* dl, double* dr) {
    std::ostringstream hw;
    hw << "steering.handwheel_deg=[[0," << x_mm * ratio * gain << "]]";
    auto j = jturn({hw.str()}, false);
    EXPECT_NEAR(joint_coordinate(m, rack, j->state.q, 0.0), x_mm * 1e-3, 1e-12);
    *dl = j->steer(j->state.q, fl) * kDeg;
    *dr = j->steer(j->state.q, fr) * kDeg;
  };
  // (b) At design height: the zero pose assembled with the rack driver at x and the two front
  // strut slides held at their design length (which fixes the front wheel travel).
  auto at_design = [&](double x_mm, double* dl, double* dr) {
    VecX q = forward_kinematics(m);
    AssemblyOptions ao;
    ao.drivers.assign(m.drivers.size(), DriverMotion{});
    for (size_t d = 0; d < m.drivers.size(); ++d)
      if (m.drivers[d].joint == rack) ao.drivers[d].value = x_mm * 1e-3;
    std::vector<CoordinateTarget> hold;
    for (const char* slide : {"fl_strut_slide", "fr_strut_slide"}) {
      const int jt = m.find_joint(slide);
      hold.push_back({jt, joint_coordinate(m, jt, q, 0.0)});
    }
    ASSERT_TRUE(assemble_positions(m, q, ao, hold).converged);
    *dl = probe->steer(q, fl) * kDeg;
    *dr = probe->steer(q, fr) * kDeg;
  };
  struct Gains {
    double g1, g10, fl10, fr10;  // °/mm at ±1 mm and ±10 mm (central differences); angles at −10 mm
  };
  auto gains = [&](auto&& pose) {
    double l[4], r[4];
    const double x[4] = {1, -1, 10, -10};
    for (int k = 0; k < 4; ++k) pose(x[k], &l[k], &r[k]);
    // Sign (data §7): rack +y yaws both wheels to the right.
    EXPECT_LT(l[0] - l[1], 0.0);
    EXPECT_LT(r[0] - r[1], 0.0);
    return Gains{((l[0] + r[0]) - (l[1] + r[1])) / 4, ((l[2] + r[2]) - (l[3] + r[3])) / 40, l[3], r[3]};
  };
  const Gains ride = gains(at_ride_height), design = gains(at_design);
  std::cout << "[ linkage ] scene " << gain << " deg/mm; static ride height: " << ride.g1 << " (+-1 mm), " << ride.g10
            << " (+-10 mm); design height: " << design.g1 << " (+-1 mm), " << design.g10
            << " (+-10 mm); at rack -10 mm, design height: fl " << design.fl10 << ", fr " << design.fr10
            << " deg (data: 2.751, 2.707)\n";
  ::testing::Test::RecordProperty("linkage_gain_ride_height_deg_per_mm", std::to_string(ride.g1));
  ::testing::Test::RecordProperty("linkage_gain_design_height_deg_per_mm", std::to_string(design.g1));
  // Tolerance: the data's 4-digit rounding (±0.00005 °/mm), plus linearity: the data's figure is
  // the secant at −10 mm ("inner +2.751°, outer +2.707°", mean 2.729° → 0.2729 °/mm), the ±1 mm
  // central difference here is the tangent at zero (its quadratic term cancels), and the model
  // itself says how far the two are apart, |g10 − g1| (0.0002 °/mm). Measured at the ride height:
  // −0.272848 °/mm, 0.00005 from the scene's value.
  EXPECT_NEAR(ride.g1, gain, 0.00005 + std::abs(ride.g10 - ride.g1));
  // At design height, the data's −10 mm wheel angles: the Ackermann split (inner − outer) is the
  // data's 0.044° to the rounding of the two angles (±0.001°). The mean there is 2.7255°, 0.13 %
  // below the data's 2.729°, and the tangent gain −0.27235 °/mm is 0.2 % below the scene's value,
  // beyond rounding and linearity: the scene's comment says "at design height", but its value is
  // the model's gain at the static ride height (6 mm lower), above. Reported, not asserted.
  EXPECT_NEAR(design.fl10 - design.fr10, 2.751 - 2.707, 0.001);
  EXPECT_LT(std::abs(design.g1 - gain), 0.01 * std::abs(gain)) << "the design-height gain is off by more than 1 %";
}

// ---------------------------------------------------------------------------------------------
// 7. No steering: the straight run stays straight, up to the drift the car's asymmetry explains.
TEST(JTurn, StraightRunIsNeutral) {
  auto j = jturn({"duration=2.0", "steering.handwheel_deg=[[0,0]]"});
  ASSERT_TRUE(j->result.ok);
  // The car's asymmetry (chassis COM y = −0.001 m) leaves the right front tyre 11 N heavier than
  // the left one, and the static toe-out (±0.12°, the bump steer of the 6 mm static compression)
  // then gives F_y ≈ ±235 N that do not quite cancel: a net side force F_0 = Σ F_y(0) ≈ −6.5 N
  // at t = 0. On its own it drives a steady drift with a_y ≈ F_0/m and r ≈ a_y/u (a circle of
  // ≈ 110 km radius). Bounds: twice those — the yaw transient overshoots (the J-turn's yaw
  // overshoot is 5 %, here 24 % at 0.2 s), and the rear tyres take up a side force of the same
  // sign as the car yaws into the drift (Σ F_y settles at −7.6 N). Measured: max |r| 0.0122 °/s
  // (estimate 0.0099), max |a_y| 0.0046 m/s² (estimate 0.0038).
  const auto t = j->channels->column("t");
  const double m = j->total_mass(), u0 = j->channels->column("speed_m_s").front();
  double F0 = 0;
  for (const char* w : kWheels) F0 += j->channels->column(std::string("fy_") + w + "_n").front();
  const double ay_est = F0 / m, r_est = ay_est / u0 * kDeg;
  std::cout << "[ neutral ] net side force at t = 0 " << F0 << " N: a_y " << ay_est << " m/s^2, r " << r_est
            << " deg/s expected; max |r| " << j->max_abs("yaw_rate_deg_s") << " deg/s, max |a_y| "
            << j->max_abs("lateral_acceleration_m_s2") << " m/s^2, r(2 s) " << j->channels->column("yaw_rate_deg_s").back()
            << " deg/s, max |roll| " << j->max_abs("roll_deg") << " deg\n";
  EXPECT_LE(j->max_abs("yaw_rate_deg_s"), 2 * std::abs(r_est));
  EXPECT_LE(j->max_abs("lateral_acceleration_m_s2"), 2 * std::abs(ay_est));
  // The drift is a steady state, not a growing one: over the second second the yaw rate has the
  // sign of F_0 and stays within 5 % of the estimate's magnitude of its final value (the yaw
  // mode settles in ~0.3 s; measured variation 2e-5 °/s).
  const auto r = j->channels->column("yaw_rate_deg_s");
  for (size_t k = 0; k < t.size(); ++k)
    if (t[k] >= 1.0) {
      EXPECT_GT(r[k] * F0, 0.0) << "t = " << t[k];
      EXPECT_NEAR(r[k], r.back(), 0.05 * std::abs(r_est)) << "t = " << t[k];
    }
  // Roll stays at the static roll of the asymmetry (0.0072° at t = 0; the drift's own roll, 0.0019°
  // the other way, reduces it); allowed 1.5× the static value.
  EXPECT_LE(j->max_abs("roll_deg"), 1.5 * std::abs(j->channels->column("roll_deg").front()));
  // The rack stays where the driver holds it, and the speed controller holds 80 km/h (the rolling
  // resistance is balanced from t = 0 by the controller's initial integral).
  EXPECT_LE(j->max_abs("rack_m"), 1e-9);
  for (double v : j->channels->column("speed_m_s")) EXPECT_NEAR(v, 80 / 3.6, 1e-3);
}


// ---------------------------------------------------------------------------------------------
// 8. Tyre laws and spinning wheels (jturn_spin.yaml: vehicle_spin.urdf, the wheels on revolute spin
// joints).

// At rest no tyre slips, so the static equilibrium cannot depend on the lateral law. Regression:
// the UA law's relaxation states were indexed past the end of z in the equilibrium (which drops
// the speed controller's state) and gave fl 4806 N / fr 3736 N instead of 4266 / 4277 N.
TEST(JTurn, UaTyresStartFromTheSameStaticEquilibriumAsFiala) {
  auto fiala = jturn({}, false);
  const auto ref = fiala->row(0.0);
  const double W = fiala->total_mass() * fiala->scene->gravity.norm();
  // UA, the one law with states; the others have none, and their rest forces are zero alike (one
  // solve per law costs ~1 s under the sanitizers).
  for (const char* law : {"ua"}) {
    auto j = jturn({std::string("tires.model=") + law}, false);
    const auto row = j->row(0.0);
    // The same equilibrium problem solved to its force tolerance (equilibrium.tolerance·W).
    for (const char* w : kWheels)
      EXPECT_NEAR(JTurn::at(row, std::string("fz_") + w + "_n"), JTurn::at(ref, std::string("fz_") + w + "_n"),
                  10 * j->scene->equilibrium.tolerance * W)
          << law << " " << w;
  }
}

// The relaxed slip angle α′ (the state) against the first-order ODE σ α̇′ = |V_x|(α − α′)
// integrated along the run's own kinematic slip angle, sampled every 1 ms, with V_x ≈ the chassis
// speed: mid-ramp (t = 0.62 s) the lag α − α′ ≈ τ α̇ is reproduced, and at the end α′ = α.
TEST(JTurn, UaRelaxedSlipAngleFollowsTheKinematicOneWithTheFirstOrderLag) {
  auto j = jturn({"duration=0.62", steer_table(45), "tires.model=ua", "outputs.every=0.001"});
  ASSERT_TRUE(j->result.ok);
  const double sigma = 0.6;  // relaxation_length of vehicle_18.urdf (vehicle-data §8.3 REL_LEN_LAT)
  const auto t = j->channels->column("t"), V = j->channels->column("speed_m_s");
  const int nz = static_cast<int>(j->state.z.size());
  ASSERT_EQ(nz, 5);  // the speed controller's integral, then α′ of fl, fr, rl, rr
  for (int w = 0; w < 4; ++w) {
    const auto a = j->channels->column(std::string("slip_angle_") + kWheels[w] + "_deg");
    // Exact update for α linear within a step at constant rate c = V/σ.
    double ap = a.front() / kDeg;
    for (size_t k = 1; k < t.size(); ++k) {
      const double h = t[k] - t[k - 1], c = 0.5 * (V[k] + V[k - 1]) / sigma, e = std::exp(-c * h);
      const double a0 = a[k - 1] / kDeg, a1 = a[k] / kDeg, slope = (a1 - a0) / h;
      ap = a1 - slope / c + (ap - a0 + slope / c) * e;
    }
    const double alpha = a.back() / kDeg, state = j->state.z(nz - 4 + j->tire(kWheels[w]));
    const double lag = alpha - ap;
    std::cout << "[ relaxation ] " << kWheels[w] << ": alpha " << alpha << " rad, state alpha' " << state
              << ", ODE alpha' " << ap << " (lag " << lag << " rad)\n";
    // V_x of the tyre against the chassis speed: the yaw rate (≤ 5 °/s here) times the half-track
    // and the steer angle's cosine shift it by ≤ 0.5 %; 2 % of the lag.
    if (w < 2) {
      EXPECT_GT(std::abs(lag), 0.1 * std::abs(alpha)) << "the front lag is not small mid-ramp";
    }
    EXPECT_NEAR(state, ap, 0.02 * std::abs(lag) + 1e-7) << kWheels[w];
  }
}

TEST(JTurn, UaSteadyStateIsThatOfTheKinematicSlip) {
  auto j = jturn({"duration=3.0", steer_table(45), "tires.model=ua"});
  ASSERT_TRUE(j->result.ok);
  const int nz = static_cast<int>(j->state.z.size());
  for (const char* w : kWheels) {
    const double alpha = JTurn::at(j->row(3.0), std::string("slip_angle_") + w + "_deg") / kDeg;
    // 2.3 s after the ramp, 85 relaxation time constants: α′ = α up to the car's own slow drift
    // (the speed controller's ~1 s mode), 0.5 % of α.
    EXPECT_NEAR(j->state.z(nz - 4 + j->tire(w)), alpha, 0.005 * std::abs(alpha)) << w;
  }
}

TEST(JTurn, SpinningWheelVariantKeepsTheTable1ModelAndAddsFourSpinJoints) {
  auto spin = jturn({}, false, "scenes/jturn_spin.yaml");
  auto paper = jturn({}, false);
  EXPECT_EQ(paper->model->nb(), 18);
  EXPECT_EQ(paper->model->ncn(), 98);
  EXPECT_EQ(spin->model->nb(), 22);
  EXPECT_EQ(spin->model->ncn(), 118);  // 98 + 4 revolute spin joints × 5
  int spinning = 0;
  for (const TireUnit& u : spin->sim->effects().tires->units) spinning += u.spins();
  EXPECT_EQ(spinning, 4);
  for (const TireUnit& u : paper->sim->effects().tires->units) EXPECT_FALSE(u.spins());
  // Same masses: the static loads agree (the wheels' mass moves from the knuckles into their own
  // bodies at the same place), to the equilibrium tolerance.
  const double W = paper->total_mass() * paper->scene->gravity.norm();
  EXPECT_NEAR(spin->total_mass(), paper->total_mass(), 1e-9);
  for (const char* w : kWheels)
    EXPECT_NEAR(JTurn::at(spin->row(0.0), std::string("fz_") + w + "_n"), JTurn::at(paper->row(0.0), std::string("fz_") + w + "_n"),
                10 * paper->scene->equilibrium.tolerance * W)
        << w;
}

// Straight at 80 km/h on spinning wheels: the front wheels roll freely and pass their rolling
// resistance to the axle (F_x = −f_r F_z, κ < 0), the driven rears push (κ > 0), and the drive
// torque holds the speed.
TEST(JTurn, SpinningWheelsRollFreelyAndTheRearsDrive) {
  auto j = jturn({"duration=2.0", "steering.handwheel_deg=[[0,0]]"}, true, "scenes/jturn_spin.yaml");
  ASSERT_TRUE(j->result.ok);
  const auto row = j->row(2.0);
  double sum_fx = 0;
  for (const char* w : kWheels) {
    const std::string s(w);
    const double fx = JTurn::at(row, "fx_" + s + "_n"), fz = JTurn::at(row, "fz_" + s + "_n"), k = JTurn::at(row, "slip_ratio_" + s);
    sum_fx += fx;
    if (s[0] == 'f') {
      // Moment balance of a free wheel at constant spin about its axis a: F_x r = M_rr + M_z (n·a),
      // M_rr = −f_r F_z r the rolling resistance and M_z (n·a) the share of the aligning moment along
      // the cambered axis (n·a = sin 2°; the static toe gives M_z ≈ ∓16 N m, i.e. F_x 4.5 % above
      // f_r F_z). The speed varies by < 1e-3 m/s (below), so I Ω̇ is ≤ 1e-4 of M_rr: 0.1 %.
      const Model& m = *j->model;
      const int t = j->tire(w);
      const TireContact c = tire_contact(m, *j->sim->effects().tires, t, j->state.q, j->state.v, 0.0, &j->state.z);
      const Transform X = body_pose(j->state.q, m.tires[t].body);
      const Vec3 a = X.R * m.tires[t].axis;
      const double r = (c.point - X * m.tires[t].center).norm();
      EXPECT_NEAR(c.rolling_resistance, -0.01 * fz, 1e-9 * fz) << w;  // tanh(222) = 1
      EXPECT_NEAR(fx * r, c.rolling_moment + c.force.mz * a.dot(c.n), 1e-3 * std::abs(c.rolling_moment)) << w;
      EXPECT_LT(k, 0.0) << w;
    } else {
      EXPECT_GT(fx, 0.0) << w;
      EXPECT_GT(k, 0.0) << w;
    }
  }
  // Constant speed: the tyres' longitudinal forces cancel, to the controller's residual m·a
  // (≤ 1e-3 m/s change over 2 s: ~1 N of the 170 N each way).
  EXPECT_NEAR(sum_fx, 0.0, 2.0);
  for (double v : j->channels->column("speed_m_s")) EXPECT_NEAR(v, 80 / 3.6, 1e-3);
}

// Braking straight without the speed controller: a = −(Σ T_w/r_w + f_r m g)/(m + Σ I_w/r_w²), the
// wheel inertias I_w (spin moments of vehicle-data §3) entering through Ω̇ = a/r.
TEST(JTurn, BrakeTorqueDeceleratesTheCarThroughTheWheelInertia) {
  const double T = 2000;  // N m in all, 60 % front: 0.4 g, far from locking (κ ≈ −0.03)
  auto j = jturn({"duration=1.2", "steering.handwheel_deg=[[0,0]]",
                  "effects=[gravity, springs, dampers, bumpstops, antiroll, tires, steering]",
                  "tires.brake_torque_n_m=[[0,0],[0.2,0],[0.3," + std::to_string(T) + "]]"},
                 true, "scenes/jturn_spin.yaml");
  ASSERT_TRUE(j->result.ok);
  const Model& m = *j->model;
  const TireSet& set = *j->sim->effects().tires;
  double thrust = 0, inertia = 0;
  for (int k = 0; k < 4; ++k) {
    const TireContact c = tire_contact(m, set, k, j->state.q, j->state.v, 0.0);
    const Tire& tire = m.tires[k];
    const double r = (c.point - body_pose(j->state.q, tire.body) * tire.center).norm();
    thrust += T * set.units[k].brake_share / r;
    inertia += tire.axis.dot(m.bodies[tire.body].inertia * tire.axis) / (r * r);
  }
  const double mass = j->total_mass(), g = j->scene->gravity.norm();
  const double expected = -(thrust + 0.01 * mass * g) / (mass + inertia);
  const auto t = j->channels->column("t"), V = j->channels->column("speed_m_s");
  // Mean deceleration over [0.8, 1.2] s, after the pitch settles (its ~1.4 Hz mode is damped).
  size_t i0 = 0, i1 = t.size() - 1;
  while (t[i0] < 0.8 - 1e-9) ++i0;
  const double a = (V[i1] - V[i0]) / (t[i1] - t[i0]);
  std::cout << "[ brake ] deceleration " << a << " m/s^2, expected " << expected << " (without the wheel inertia "
            << -(thrust + 0.01 * mass * g) / mass << ")\n";
  // The loaded radii are taken at the end; over [0.8, 1.2] s they and the slip change by little:
  // 1 % (the wheel-inertia term is 5 %, so the test tells it apart).
  EXPECT_NEAR(a, expected, 0.01 * std::abs(expected));
}

// The J-turn's steady state against the K&C rig (vehicle/kc_rig.hpp), axle by axle. The rig clamps the
// chassis, sets its pads to the J-turn's wheel travels and its rack to the J-turn's, and finds the
// pose by its own static solve; the J-turn's loads on every other body — the tyres' forces and
// moments, gravity with the inertial forces −m a, −J ω̇ − ω × Jω of its accelerations (from the
// dynamics at the final state), the dampers — are applied at that pose, rotated by the chassis's
// rotation. Then (1) the rig's pose is the J-turn's, (2) the pads carry nothing: the J-turn's
// suspension is in the balance the rig computes, and (3) the pad forces of each load give the
// roll-moment budget of the load transfer: elastic (springs, bars, stops: what the rig's roll
// stiffness carries), geometric (the lateral and longitudinal tyre forces through the linkage:
// jacking), and the unsprung bodies' weight and inertia; (4) the rig's roll stiffness figure turns
// the elastic moment into the J-turn's suspension roll.
TEST(JTurn, SteadyStateIsTheKcRigsEquilibriumAxleByAxle) {
  auto j = jturn({"duration=3.0", steer_table(45)});
  ASSERT_TRUE(j->result.ok);
  const Model& m = *j->model;
  const Effects& E = j->sim->effects();
  const double t = j->state.t;
  const VecX &q = j->state.q, &v = j->state.v, &z = j->state.z;
  VecX vdot, lambda;
  j->sim->dynamics().accelerations(t, q, v, z, vdot, lambda);
  const int cb = j->chassis.body;
  // The rig's world is the chassis's design frame: forces turn by R = R_design R_Jturnᵀ.
  VecX qd = forward_kinematics(m);
  ASSERT_TRUE(assemble_positions(m, qd).converged);
  const Mat3 R = body_pose(qd, cb).R * body_pose(q, cb).R.transpose();
  auto to_rig = [&](const VecX& QJ) {
    VecX Q = QJ;
    for (int b = 0; b < m.nb(); ++b) Q.segment<3>(6 * b) = R * QJ.segment<3>(6 * b);
    Q.segment<6>(6 * cb).setZero();  // the clamp takes the chassis's own
    return Q;
  };
  const TireSet& tires = *E.tires;
  VecX Qv = VecX::Zero(m.ngc()), Qh = VecX::Zero(m.ngc()), Qi = VecX::Zero(m.ngc()), Qd;
  for (int k = 0; k < static_cast<int>(m.tires.size()); ++k) {
    const TireContact c = tire_contact(m, tires, k, q, v, tire_drive_force(E, k, q, v, z), &z);
    ASSERT_TRUE(c.in_contact);
    add_world_force(q, Qv, m.tires[k].body, c.point, c.fz * c.n);
    add_world_force(q, Qh, m.tires[k].body, c.point, c.force.fx * c.e_x + c.force.fy * c.e_y, c.force.mz * c.n);
  }
  for (int b = 0; b < m.nb(); ++b) {
    const Body& body = m.bodies[b];
    const Vec3 w = v.segment<3>(6 * b + 3);
    Qi.segment<3>(6 * b) = body.mass * (j->scene->gravity - vdot.segment<3>(6 * b));
    Qi.segment<3>(6 * b + 3) = -body.inertia * vdot.segment<3>(6 * b + 3) - w.cross(body.inertia * w);
  }
  Effects dampers;
  dampers.dampers = true;
  generalized_forces(m, dampers, t, q, v, z, Qd);
  const std::vector<VecX> loads{to_rig(Qv), to_rig(Qh), to_rig(Qi), to_rig(Qd)};
  std::vector<KcLoad> applied;
  for (const VecX& L : loads) applied.push_back([L](const VecX&, VecX& Q) { Q += L; });

  const int rack = m.find_joint("steering_rack");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Transform X_C = j->chassis_frame(q), X_C0 = j->chassis_frame(qd);
  for (const char* axle : {"front", "rear"}) {
    SCOPED_TRACE(axle);
    KcOptions o;
    o.axle = axle;
    // The axle's tyres and the J-turn's travels (wheel-centre height in C from design).
    const int kl = j->tire(std::string(axle) == "front" ? "fl" : "rl"), kr = j->tire(std::string(axle) == "front" ? "fr" : "rr");
    auto centre_in = [&](const Transform& X, const VecX& qq, int k) {
      return Vec3(X.inverse() * (body_pose(qq, m.tires[k].body) * m.tires[k].center));
    };
    const double zl = centre_in(X_C, q, kl).z() - centre_in(X_C0, qd, kl).z(), zr = centre_in(X_C, q, kr).z() - centre_in(X_C0, qd, kr).z();
    const KcHeld h = kc_hold(m, o, zl, zr, joint_coordinate(m, rack, q, nan), applied);
    ASSERT_EQ(h.left_tire, kl);
    // (1) The pose: both wheel centres where the J-turn has them in C: the pads hold the heights,
    // the linkage does the rest (the rig's solves converge to 1e-12 m; measured 1e-14).
    const Transform X_R = body_pose(h.q, cb) * j->chassis.X_BC;
    for (int k : {kl, kr}) EXPECT_LT((centre_in(X_R, h.q, k) - centre_in(X_C, q, k)).norm(), 1e-10) << m.tires[k].name;
    // (2) The balance, per pad: the sum of the loads' pad forces. The J-turn's accelerations and
    // the rig's multipliers are two different linear solves on the same forces; on 4 kN wheel loads
    // they agree to a few 1e-3 N (measured 2e-3). The bound, 0.01 N, is 2.5e-6 of the load and
    // 30 times below the smallest budget term below (the dampers', 0.3 N·m at t/2 = 0.75 m).
    const char* names[5] = {"elastic", "tyre vertical", "tyre lateral and longitudinal", "unsprung weight and inertia", "dampers"};
    std::array<std::array<double, 2>, 5> pads{h.elastic, h.applied[0], h.applied[1], h.applied[2], h.applied[3]};
    for (int side = 0; side < 2; ++side) {
      double sum = 0;
      for (const auto& p : pads) sum += p[side];
      std::cout << "[ budget ] " << (side ? "right" : "left") << " pad: sum of the loads' forces " << sum << " N\n";
      EXPECT_NEAR(sum, 0.0, 0.01) << (side ? "right" : "left") << " pad";
    }
    // (3) The roll-moment budget (N·m, (F_right − F_left)·t/2 of each load's pad forces: its share
    // of the moment the pads would have to make up).
    const double track = centre_in(X_C0, qd, kl).y() - centre_in(X_C0, qd, kr).y();
    std::cout << "[ budget ] " << axle << " travels left " << zl * 1e3 << " mm, right " << zr * 1e3 << " mm; roll moment (N m):";
    for (int k = 0; k < 5; ++k) std::cout << " " << names[k] << " " << (pads[k][1] - pads[k][0]) * track / 2 << ";";
    std::cout << "\n";
    // (4) The suspension roll from the rig's figure: the elastic moment over the axle's roll
    // stiffness at design, against the J-turn's axle roll atan((z_R − z_L)/t). They differ by how
    // the stiffness changes between design and the J-turn's travels: in pure roll by 0.7 % at 3°
    // (the rig's roll table, front; 0.2 % rear), and with the heave (front +13 mm: the parallel
    // table's front wheel rate is 3 % higher there, and the springs carry half of the front roll
    // stiffness: 1.5 %). Together under 2 %.
    KcOptions ro = o;
    ro.events = {};
    const double K = run_kc(m, ro).figure("roll_stiffness_N_m_per_rad");
    const double M_el = (h.elastic[1] - h.elastic[0]) * track / 2, roll_axle = std::atan((zr - zl) / track);
    std::cout << "[ budget ] " << axle << " suspension roll: elastic moment / rig roll stiffness " << M_el << " / " << K << " = "
              << M_el / K * kDeg << " deg; J-turn " << roll_axle * kDeg << " deg\n";
    EXPECT_NEAR(M_el / K, roll_axle, 0.02 * roll_axle);
  }
  std::cout << "[ budget ] J-turn roll " << JTurn::at(j->row(t), "roll_deg") << " deg: the suspension roll and the tyres' vertical deflection\n";
}

}  // namespace
}  // namespace loopsim
