// The J-turn's cost per stage (Google Benchmark): at the state of the vehicle in the steady turn
// (t = 4 s of models/scenes/jturn.yaml), the time of each piece of one right-hand-side evaluation
// and of one projection after a step. tools/benchmark-jturn prints it with the whole-run table.
#include <benchmark/benchmark.h>

#include <memory>

#include "dynamics/constraints.hpp"
#include "dynamics/effects.hpp"
#include "parse/scene_yaml.hpp"
#include "parse/urdf.hpp"
#include "sim/simulation.hpp"
#include "solver/projection.hpp"

namespace loopsim {
namespace {

struct Turn {
  std::unique_ptr<Scene> scene;
  std::unique_ptr<Model> model;
  std::unique_ptr<Simulation> sim;
  State state;
};

// The vehicle 2 s into the turn, without outputs or rendering.
Turn& turn() {
  static Turn t = [] {
    Turn x;
    x.scene = std::make_unique<Scene>(parse_scene_file(std::string(LOOPSIM_MODELS_DIR) + "/scenes/jturn.yaml",
                                                       {"duration=4.0", "render.enabled=false", "outputs.channels=false", "outputs.bodies=[]"}));
    Diagnostics d;
    x.model = std::make_unique<Model>(load_model(x.scene->model, {}, d));
    x.sim = std::make_unique<Simulation>(*x.model, *x.scene);
    x.state = x.sim->initial_state();
    x.sim->run(x.state, {});
    return x;
  }();
  return t;
}

void BM_JTurnStage(benchmark::State& bs, const std::string& stage) {
  Turn& t = turn();
  const Model& m = *t.model;
  const Effects& e = t.sim->effects();
  Dynamics& dyn = t.sim->dynamics();
  ProjectionWorkspace ws(m);
  set_driver_motion(e, t.state.t, ws.constraints);
  KktSolver& kkt = dyn.kkt();
  VecX Q, gamma, x, y;
  evaluate_constraints(m, t.state.q, ws.constraints, ws.phi, &ws.J);
  kkt.factorize(ws.J);
  generalized_forces(m, e, t.state.t, t.state.q, t.state.v, t.state.z, Q);
  evaluate_gamma(m, t.state.q, t.state.v, ws.constraints, gamma);
  ProjectionOptions po;
  po.tolerance = t.scene->solver.projection_tolerance;
  // A position error like one integration step leaves behind (1e-7 m on every coordinate).
  VecX dq = VecX::Constant(m.ngc(), 1e-7);
  for (auto _ : bs) {
    if (stage == "constraints") {
      evaluate_constraints(m, t.state.q, ws.constraints, ws.phi, &ws.J);
      benchmark::DoNotOptimize(ws.phi.data());
    } else if (stage == "gamma") {
      evaluate_gamma(m, t.state.q, t.state.v, ws.constraints, gamma);
      benchmark::DoNotOptimize(gamma.data());
    } else if (stage == "forces") {
      generalized_forces(m, e, t.state.t, t.state.q, t.state.v, t.state.z, Q);
      benchmark::DoNotOptimize(Q.data());
    } else if (stage == "factorize") {
      kkt.factorize(ws.J);
    } else if (stage == "solve") {
      kkt.solve(Q, gamma, x, y);
      benchmark::DoNotOptimize(x.data());
    } else if (stage == "projection") {
      bs.PauseTiming();
      VecX q = t.state.q, v = t.state.v;
      apply_increment(q, dq);
      bs.ResumeTiming();
      project_positions(m, q, kkt, ws, po);
      project_velocities(m, q, v, kkt, ws, po);
      benchmark::DoNotOptimize(v.data());
    } else if (stage == "rhs") {
      VecX yy(m.nq() + m.ngc() + e.aux_size()), ydot;
      yy << t.state.q, t.state.v, t.state.z;
      dyn.factorized_at(VecX());
      dyn.derivative(t.state.t, yy, ydot);
      benchmark::DoNotOptimize(ydot.data());
    }
  }
  bs.counters["bodies"] = m.nb();
  bs.counters["rows"] = m.ncn();
}

BENCHMARK_CAPTURE(BM_JTurnStage, constraints, std::string("constraints"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_JTurnStage, gamma, std::string("gamma"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_JTurnStage, forces, std::string("forces"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_JTurnStage, factorize, std::string("factorize"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_JTurnStage, solve, std::string("solve"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_JTurnStage, rhs, std::string("rhs"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_JTurnStage, projection, std::string("projection"))->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace loopsim

BENCHMARK_MAIN();
