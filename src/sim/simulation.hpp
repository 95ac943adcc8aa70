// The step loop (DESIGN.md §1): integrate → normalize quaternions → project positions (Eq. 17) →
// project velocities (Eq. 21) → accelerations (Eq. 23) at the projected state, with output rows
// on their own clock (Hermite interpolation between accepted steps) and every cost and accuracy
// figure counted.
#pragma once

#include <csignal>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dynamics/effects.hpp"
#include "io/output_sink.hpp"
#include "model/model.hpp"
#include "model/scene.hpp"
#include "model/state.hpp"
#include "solver/dynamics.hpp"
#include "solver/equilibrium.hpp"
#include "solver/integrator.hpp"
#include "solver/projection.hpp"

namespace loopsim {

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


// One simulation of a Model (MuJoCo's mjData, Pinocchio's Data): the Model is immutable and may be
// shared; a Simulation holds everything one run changes — the resolved effects and their inputs,
// the Dynamics with its KKT factorization and workspaces, the integrator, the current state, the
// output clocks and the counters. Two simulations of one Model run independently.
//
// A run is start() → step()… / advance_to(t) → finish(); run() does all three to scene.duration.
// Each step() is the same sequence of named stages (DESIGN.md §1, §7.4):
//   integrate          one accepted step of the scene's integrator, ending on the next input corner,
//                      the end time or the advance_to() target, whichever comes first
//   normalize          the quaternions back to unit length
//   project_positions  Eq. 17 (Eq. 17-a with method lp)         ┐ mlp and lp only; with baumgarte
//   project_velocities Eq. 21 (Eq. 21-a), factorization kept     ┘ and none: π measured only
//   accelerations      ẏ at the projected state (Eq. 23), through the integrator's accepted()/restart()
//   sample             each sink's samples in (t₀, t], Hermite-interpolated on its own clock
class Simulation {
 public:
  // Resolves the scene against the model; throws InputError (scene line) for unknown names.
  Simulation(const Model& model, const Scene& scene);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // Assembled initial state: the scene's joint positions (forward kinematics), the held
  // coordinates fixed, positions solved onto the manifold, then velocities from the given rates.
  // Throws InputError naming the worst constraint when that fails.
  State initial_state();

  // Runs to scene.duration (or until the simulation fails; the rows written so far stay valid):
  // start(state, sinks), step() until the end time, finish(); state is left at the time reached.
  RunResult run(State& state, const std::vector<OutputSink*>& sinks,
                const std::function<void(double t, double wall)>& progress = {});

  // --- Stepping -------------------------------------------------------------------------------
  // Starts a run at `initial` (t is taken as 0: the scene's inputs are functions of the run's
  // time), with the sinks sampled from there on (each at t = 0 first). A run already started is
  // discarded (its state's vectors are reused, so references into state() stay valid). The sinks
  // must outlive the run; they are flushed by finish(), not closed. Throws std::invalid_argument
  // for a state of the wrong size or not finite.
  void start(const State& initial, const std::vector<OutputSink*>& sinks = {});
  bool started() const { return run_ != nullptr; }
  // One accepted step (the stages above). Returns false, taking no step, when the run has failed
  // or been stopped (result() says why) or stands at end_time().
  bool step();
  // Steps until the time is exactly t (the last step is shortened to land on it); t beyond
  // end_time() moves the end time there. Returns false when the run fails or is stopped first.
  bool advance_to(double t);
  // Ends the run: a last sample on every clock that has none at the time reached, the counters,
  // the sinks flushed. Returns what run() returns; the current state stays readable.
  RunResult finish();
  // The end time of the run (scene.duration unless moved): steps land on it and stop there.
  double end_time() const { return end_time_; }
  void set_end_time(double t);

  // The current state: projected onto the manifold after every step (mlp, lp), quaternions unit.
  const State& state() const;
  double time() const { return state().t; }
  // The run so far: ok, failure, and the counters up to the last step.
  const RunResult& result() const;
  // v̇ (6·nb) and λ (ncn, Eq. 23) at the current state, from a Dynamics of their own (the run's
  // factorization and counters are untouched).
  const VecX& accelerations();
  const VecX& multipliers();
  // A 1-DOF joint's or loop's coordinate (rad, unwrapped across ±π from the previous reading;
  // m) and its rate at the current state; throws std::invalid_argument for other names.
  double joint_position(const std::string& joint);
  double joint_velocity(const std::string& joint);
  // A link's frame in the world at the current state (URDF link frame, not the body's COM frame).
  Transform link_pose(const std::string& link) const;

  // --- Inputs between steps -------------------------------------------------------------------
  // An effort on a 1-DOF joint or loop (N·m on a revolute, N on a prismatic, along its
  // coordinate), held constant until set again, added to the scene's loads on that joint.
  // Throws std::invalid_argument for a name that is not such a joint. The integrator restarts at
  // the next step (a jump of the input), as at an input table's corner.
  void set_joint_effort(const std::string& joint, double effort);
  // A <driver>'s motion from now on: value + rate·(t − now), replacing its scene profile.
  void set_driver(const std::string& driver, double value, double rate = 0.0);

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
  struct Run;  // the integrator, the clocks and the counters of a started run
  const Model& model_;
  const Scene& scene_;
  Effects effects_;
  Method method_;
  LinearSolverKind linear_;
  BaumgarteGains gains_;
  std::unique_ptr<Dynamics> dynamics_;
  ProjectionOptions projection_;
  std::vector<int> redundant_;
  std::optional<EquilibriumResult> equilibrium_;
  const volatile std::sig_atomic_t* stop_ = nullptr;
  double end_time_;
  std::unique_ptr<Run> run_;
  std::map<int, size_t> input_loads_;
  std::map<int, double> unwrap_;       // joint → its last reading (angles unwrapped from there)
  int scalar_joint(const std::string& name, const char* what) const;  // joint → its set_joint_effort load in effects_.loads
  void settle(VecX& q, const std::vector<DriverMotion>& drivers);
  // One step towards `limit` (end_time_ or an advance_to target); false when none was taken or
  // the run stopped.
  bool step_to(double limit);
  // The stages of a step (above), on the run's state.
  bool integrate(double limit, bool& at_break);
  bool project(VecX& q, VecX& v);
  void sample(double t0, const VecX& y0, const VecX& f0, bool at_break);
  void fail(const std::string& why);
  void require_run(const char* what) const;
};

}  // namespace loopsim
