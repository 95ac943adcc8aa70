// Solver benchmarks (Google Benchmark): cost per step against model size for the KKT
// factorizations (kkt: the block LDLᵀ; kkt-simplicial: Eigen's SimplicialLDLT of the same matrix;
// schur), and cost per projection iteration for mlp (Eq. 17/21) against lp (17-a/21-a).
// Run with tools/bench (prints the table the README quotes).
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "dynamics/kinematics.hpp"
#include "model/model_builder.hpp"
#include "sim/simulation.hpp"
#include "solver/perturbation.hpp"
#include "solver/projection.hpp"
#include "chain_models.hpp"

namespace loopsim {
namespace {

using chain_models::bar;
using chain_models::revolute;
constexpr auto n_four_bar = chain_models::four_bar_chain;

// A hub: a free chassis carrying `arms` suspension-like loops (an arm revolute on the chassis, a
// link revolute on the arm, its tip held at 0.5 m from a chassis point by a distance loop): one DOF
// per arm, and 6 rows per arm on the chassis, as the joints of a vehicle meet on its chassis.
Model hub(int arms) {
  RobotSpec spec;
  spec.name = "hub";
  spec.file = "generated";
  spec.links.push_back(LinkSpec{"ground", {}, {}, {}, {}});
  spec.links.push_back(bar("chassis", Vec3::Zero(), 1000.0));
  spec.links.back().inertial->inertia = Vec3(400, 1500, 1700).asDiagonal();
  JointSpec free;
  free.name = "free";
  free.type = JointType::Floating;
  free.parent = "ground";
  free.child = "chassis";
  spec.joints.push_back(free);
  for (int k = 0; k < arms; ++k) {
    const std::string a = "arm" + std::to_string(k), l = "link" + std::to_string(k);
    const double angle = 2.0 * M_PI * k / arms;
    const Vec3 base(std::cos(angle), std::sin(angle), 0.0);
    spec.links.push_back(bar(a, Vec3(0, 0.5, 0), 5.0));
    spec.links.push_back(bar(l, Vec3(0.5, 0, 0), 2.0));
    JointSpec j1 = revolute("arm_pivot" + std::to_string(k), "chassis", a, base);
    j1.axis = Vec3::UnitX();
    spec.joints.push_back(j1);
    JointSpec j2 = revolute("link_pivot" + std::to_string(k), a, l, Vec3(0, 1, 0));
    j2.axis = Vec3(1, 0, 1);
    spec.joints.push_back(j2);
    JointSpec loop;
    loop.name = "strut" + std::to_string(k);
    loop.is_loop = true;
    loop.type = JointType::Distance;
    loop.parent = "chassis";
    loop.child = l;
    loop.X_PJ.p = base + Vec3(1, 1, 0.5);  // the link tip (base + (1, 1, 0)) is 0.5 m below it
    loop.X_CJ.p = Vec3(1, 0, 0);
    loop.length = 0.5;
    spec.loops.push_back(loop);
  }
  Diagnostics d;
  return build_model(spec, d);
}

Scene bench_scene(const std::string& method, const std::string& linear) {
  Scene s;
  s.file = s.name = "bench";
  s.duration = 1e9;
  s.effects = std::vector<std::string>{"gravity"};
  s.gravity = Vec3(0, -9.81, 0);
  s.solver.method = *method_from_name(method);
  s.solver.integrator = IntegratorKind::Rk4;
  s.solver.linear = *linear_solver_from_name(linear);
  s.solver.step = 1e-3;
  s.solver.projection_tolerance = 1e-10;
  s.outputs.every = 1e9;
  return s;
}

// Redundant rows of the chain: each loop's out-of-plane point row and its two axis rows.
std::vector<int> chain_redundant_rows(const Model& m) {
  std::vector<int> rows;
  for (int r = 0; r < m.ncn(); ++r) {
    const auto& label = m.row_labels[r];
    if (label.rfind("loop", 0) == 0 &&
        (label.find("point.z") != std::string::npos || label.find("·h_s") != std::string::npos))
      rows.push_back(r);
  }
  return rows;
}

// Wall time per simulated step (rk4, h = 1 ms, projection after each step) from the chain at a
// crank angle of 45° under gravity: the state is consistent by construction.
void BM_FourBarChainStep(benchmark::State& bs, const std::string& linear) {
  const int n = static_cast<int>(bs.range(0));
  const Model m = n_four_bar(n);
  std::map<std::string, double> angles;
  for (int k = 0; k <= n; ++k) angles["pivot" + std::to_string(k)] = M_PI / 4;
  for (int k = 0; k < n; ++k) angles["hang" + std::to_string(k)] = -M_PI / 4;
  const Scene scene = bench_scene("mlp", linear);
  long steps = 0, iterations = 0, factorizations = 0;
  for (auto _ : bs) {
    bs.PauseTiming();
    Scene sc = scene;
    sc.duration = 0.01;  // 10 steps per iteration
    // The same tolerance per row for every N: π (Eq. 18) sums ncn rows, and the long chain of
    // slender bars (axial inertia 1e-4) reaches π ≈ 4e-8 for N = 1000 at best.
    sc.solver.projection_tolerance = 1e-11 * m.ncn();
    Simulation sim(m, sc);
    sim.set_redundant_rows(chain_redundant_rows(m));
    State st;
    st.q = forward_kinematics(m, angles);
    st.v = VecX::Zero(m.ngc());
    bs.ResumeTiming();
    const RunResult r = sim.run(st, {});
    if (!r.ok) bs.SkipWithError(r.failure.c_str());
    steps += r.stats.steps;
    iterations += r.stats.projection_iterations;
    factorizations += r.stats.factorizations;
  }
  bs.counters["iterations_per_step"] = static_cast<double>(iterations) / static_cast<double>(steps);
  bs.counters["factorizations_per_step"] = static_cast<double>(factorizations) / static_cast<double>(steps);
  bs.counters["bodies"] = m.nb();
  bs.counters["rows"] = m.ncn();
  bs.counters["per_step"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK_CAPTURE(BM_FourBarChainStep, kkt, std::string("kkt"))->Arg(1)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FourBarChainStep, kkt_simplicial, std::string("kkt-simplicial"))->Arg(1)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FourBarChainStep, schur, std::string("schur"))->Arg(1)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

// One factorization + solve of Eq. 23 on the hub (a chassis with many joints).
void BM_HubAccelerations(benchmark::State& bs, LinearSolverKind kind) {
  const Model m = hub(static_cast<int>(bs.range(0)));
  Effects e;
  e.gravity = true;
  e.g = Vec3(0, 0, -9.81);
  Dynamics dyn(m, e, kind);
  VecX q = forward_kinematics(m), v = VecX::Zero(m.ngc()), vdot, lambda;
  for (auto _ : bs) {
    dyn.factorized_at(VecX());  // force a new factorization
    dyn.accelerations(0.0, q, v, VecX(), vdot, lambda);
    benchmark::DoNotOptimize(vdot.data());
  }
  bs.counters["rows"] = m.ncn();
  bs.counters["rows_on_chassis"] = 6.0 * static_cast<double>(bs.range(0));
}
BENCHMARK_CAPTURE(BM_HubAccelerations, kkt, LinearSolverKind::Augmented)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_HubAccelerations, kkt_simplicial, LinearSolverKind::AugmentedSimplicial)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_HubAccelerations, schur, LinearSolverKind::Schur)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond);

// One position projection iteration (evaluate Φ, Φ_q, factorize, solve, update) for mlp and lp,
// on the chain with N = 10, from a fixed perturbation. Measured in one run, same model and state.
void BM_ProjectionIteration(benchmark::State& bs, ProjectionMethod method) {
  const Model m = n_four_bar(10);
  std::map<std::string, double> angles;
  for (int k = 0; k <= 10; ++k) angles["pivot" + std::to_string(k)] = M_PI / 4;
  for (int k = 0; k < 10; ++k) angles["hang" + std::to_string(k)] = -M_PI / 4;
  VecX q0 = forward_kinematics(m, angles);
  Perturbation(3).apply(q0, m.nb(), 1e-6, 1e-6);
  KktSolver kkt(m, LinearSolverKind::Augmented);
  std::vector<char> active(m.ncn(), 1);
  for (int r : chain_redundant_rows(m)) active[r] = 0;
  kkt.set_active_rows(active);
  ProjectionWorkspace ws(m);
  ProjectionOptions o;
  o.method = method;
  o.tolerance = 0.0;
  o.max_iterations = 3;
  long iterations = 0;
  for (auto _ : bs) {
    VecX q = q0;
    const ProjectionResult r = project_positions(m, q, kkt, ws, o);
    iterations += r.iterations;
    benchmark::DoNotOptimize(q.data());
  }
  bs.counters["per_iteration"] = benchmark::Counter(static_cast<double>(iterations), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK_CAPTURE(BM_ProjectionIteration, mlp, ProjectionMethod::Mlp)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ProjectionIteration, lp, ProjectionMethod::Lp)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace loopsim

BENCHMARK_MAIN();
