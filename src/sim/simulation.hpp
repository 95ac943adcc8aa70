// The step loop (DESIGN.md §1): integrate → normalize quaternions → project positions (Eq. 17) →
// project velocities (Eq. 21) → accelerations (Eq. 23) at the projected state, with output rows
// on their own clock (Hermite interpolation between accepted steps) and every cost and accuracy
// figure counted.
#pragma once

#include <csignal>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dynamics/effects.hpp"
#include "model/model.hpp"
#include "model/scene.hpp"
#include "model/state.hpp"
#include "solver/dynamics.hpp"
#include "solver/equilibrium.hpp"
#include "solver/integrator.hpp"
#include "solver/projection.hpp"

namespace loopsim {

// Receives the state at its own output times t = 0, P, 2P, ... (and the final time when P does not
// divide the duration), interpolated between integration steps: P = period(), or the scene's
// outputs.every when period() is 0. Frames have their own clock (render.fps), CSVs theirs.
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  virtual double period() const { return 0.0; }
  // z: the effects' auxiliary states (Effects::aux_size(), often empty).
  virtual void sample(double t, const VecX& q, const VecX& v, const VecX& z) = 0;
  // A sink that needs the accelerations v̇ at its samples says so; the run then calls
  // sample_with_accelerations with v̇ of the same interpolant the sample's state comes from (the
  // derivative of the step's cubic Hermite, O(h³)), instead of the sink solving Eq. 23 again at
  // every sample.
  virtual bool uses_accelerations() const { return false; }
  virtual void sample_with_accelerations(double t, const VecX& q, const VecX& v, const VecX& z, const VecX& /*vdot*/) {
    sample(t, q, v, z);
  }
  // Writes out what the sink holds so far (a file sink batches its rows), checked (OutputError);
  // run() calls it before it returns, so its files are whole to the time reached.
  virtual void flush() {}
  // Closes what the sink writes, checked (OutputError); sample() throws OutputError too.
  virtual void close() {}
};

struct RunStats {
  double wall_time_s = 0.0, cpu_time_s = 0.0;
  long steps = 0, rejected_steps = 0, rhs_evaluations = 0, factorizations = 0;
  long jacobian_evaluations = 0, newton_iterations = 0;
  long position_projections = 0, projection_iterations = 0;  // position + velocity iterations
  long position_iterations = 0, velocity_iterations = 0;
  // Singular poses (projection.hpp): steps whose velocity projection had rows released as
  // numerically dependent, the passages they form (consecutive such steps), and the largest
  // velocity π at them (it may exceed the tolerance there: the rest lies in released directions).
  long singular_steps = 0, singular_passages = 0;
  double max_singular_velocity_violation = 0.0;
  long projections_at_floor = 0;         // converged within the rounding floor, not the tolerance
  double max_position_violation = 0.0;   // π (Eq. 18) after each step (after projection, if any)
  double max_velocity_violation = 0.0;   // π (Eq. 22)
  bool energy_tracked = false;
  double energy_initial = 0.0, energy_final = 0.0, max_energy_drift = 0.0;  // J
};

struct RunResult {
  bool ok = true;
  bool interrupted = false;              // the stop flag was raised (SIGINT, SIGTERM): ok is false
  bool output_failed = false;            // a sink could not write (OutputError): ok is false
  std::string failure;                   // one line: time, what failed, the worst constraint
  double t_end = 0.0;
  RunStats stats;
};

enum class Method { Mlp, Lp, Baumgarte, None };
Method method_from_string(const std::string& s);

class Simulation {
 public:
  // Resolves the scene against the model; throws InputError (scene line) for unknown names.
  Simulation(const Model& model, const Scene& scene);

  // Assembled initial state: the scene's joint positions (forward kinematics), the held
  // coordinates fixed, positions solved onto the manifold, then velocities from the given rates.
  // Throws InputError naming the worst constraint when that fails.
  State initial_state();

  // Runs to scene.duration (or until the simulation fails; the rows written so far stay valid).
  RunResult run(State& state, const std::vector<OutputSink*>& sinks,
                const std::function<void(double t, double wall)>& progress = {});

  // A flag (set by a signal handler) checked before every step: when it is non-zero the run stops
  // there, as a clean end (RunResult::interrupted) with the samples so far written.
  void set_stop_flag(const volatile std::sig_atomic_t* flag) { stop_ = flag; }

  const Effects& effects() const { return effects_; }
  // Rows found redundant at the assembled initial pose and switched off in every solve.
  const std::vector<int>& redundant_rows() const { return redundant_; }
  // Sets them directly, for callers that build a consistent state themselves (benchmarks of models
  // too large for the dense rank analysis of initial_state()).
  void set_redundant_rows(const std::vector<int>& rows);
  const Scene& scene() const { return scene_; }
  const Model& model() const { return model_; }
  double energy(const State& s) const;
  // The static solve initial_state() made (when the scene asks for equilibrium).
  const std::optional<EquilibriumResult>& equilibrium() const { return equilibrium_; }
  Dynamics& dynamics() { return *dynamics_; }

 private:
  const Model& model_;
  const Scene& scene_;
  Effects effects_;
  Method method_;
  std::unique_ptr<Dynamics> dynamics_;
  ProjectionOptions projection_;
  std::vector<int> redundant_;
  std::optional<EquilibriumResult> equilibrium_;
  const volatile std::sig_atomic_t* stop_ = nullptr;
  void settle(VecX& q, const std::vector<DriverMotion>& drivers);
};

}  // namespace loopsim
