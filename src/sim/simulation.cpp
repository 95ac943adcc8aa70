#include "sim/simulation.hpp"

#include <limits>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <sstream>

#include "dynamics/chassis.hpp"
#include "dynamics/force_element.hpp"
#include "dynamics/kinematics.hpp"
#include "solver/assembly.hpp"
#include "solver/equilibrium.hpp"
#include "solver/mobility.hpp"

namespace loopsim {

namespace {

std::string fmt(double x, int precision = 4) {
  std::ostringstream s;
  s.precision(precision);
  s << x;
  return s.str();
}

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

void normalize_quaternions(VecX& q, int nb) {
  for (int b = 0; b < nb; ++b) q.segment<4>(7 * b + 3).normalize();
}

// Cubic Hermite interpolation of y between (t0, y0, f0) and (t1, y1, f1).
VecX hermite(double t, double t0, const VecX& y0, const VecX& f0, double t1, const VecX& y1, const VecX& f1) {
  const double h = t1 - t0, s = (t - t0) / h;
  const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
  const double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
  return h00 * y0 + h10 * h * f0 + h01 * y1 + h11 * h * f1;
}

// Its time derivative.
VecX hermite_rate(double t, double t0, const VecX& y0, const VecX& f0, double t1, const VecX& y1, const VecX& f1) {
  const double h = t1 - t0, s = (t - t0) / h;
  const double d00 = 6 * s * (s - 1), d10 = (3 * s - 1) * (s - 1), d01 = -d00, d11 = s * (3 * s - 2);
  return (d00 / h) * y0 + d10 * f0 + (d01 / h) * y1 + d11 * f1;
}

}  // namespace

Simulation::Simulation(const Model& model, const Scene& scene)
    : model_(model),
      scene_(scene),
      effects_(make_effects(model, scene)),
      method_(scene.solver.method),
      linear_(scene.solver.linear),
      end_time_(scene.duration) {
  if (model.nb() == 0)
    throw InputError(scene.model_where, "model " + model.file + " has no moving body: every link is welded to the ground (fixed joints only); there is nothing to simulate");
  gains_.enabled = method_ == Method::Baumgarte;
  gains_.alpha = scene.solver.baumgarte_alpha;
  gains_.beta = scene.solver.baumgarte_beta;
  dynamics_ = std::make_unique<Dynamics>(model_, effects_, linear_, gains_);
  projection_.method = method_ == Method::Lp ? ProjectionMethod::Lp : ProjectionMethod::Mlp;
  projection_.tolerance = scene.solver.projection_tolerance;
  projection_.max_iterations = scene.solver.max_projection_iterations;
  for (const auto& [name, init] : scene.initial) {
    if (model.find_tree_joint(name) < 0 && model.find_joint(name) < 0)
      throw InputError(init.where, "initial value for unknown joint '" + name + "' (not a joint or loop of " + model.file + ")");
  }
  for (const auto& name : scene.hold) {
    const int j = model.find_joint(name);
    if (j < 0 || !has_scalar_coordinate(model.joints[j].type))
      throw InputError(scene.hold_where, "cannot hold '" + name + "': not a revolute, continuous or prismatic joint or loop of " + model.file);
  }
  for (const auto& p : scene.outputs.points)
    if (model.find_link(p.link) < 0) throw InputError(p.where, "output point '" + p.name + "' names unknown link '" + p.link + "'");
  for (const auto& l : scene.outputs.bodies)
    if (model.find_link(l) < 0) throw InputError(scene.outputs.where, "outputs.bodies names unknown link '" + l + "'");
  for (const auto& j : scene.outputs.joints)
    if (model.find_joint(j) < 0) throw InputError(scene.outputs.where, "outputs.joints names unknown joint '" + j + "'");
}

double Simulation::energy(const State& s) const {
  return kinetic_energy(model_, s.v) + potential_energy(model_, effects_, s.q);
}

State Simulation::initial_state() {
  std::map<std::string, double> positions;
  for (const auto& [name, init] : scene_.initial)
    if (model_.find_tree_joint(name) >= 0 && init.position) positions[name] = *init.position;
  State s;
  s.q = forward_kinematics(model_, positions);
  std::vector<CoordinateTarget> hold;
  for (const auto& name : scene_.hold) {
    const int j = model_.find_joint(name);
    const auto it = scene_.initial.find(name);
    const double value = it != scene_.initial.end() && it->second.position
                             ? *it->second.position
                             : joint_coordinate(model_, j, s.q, std::numeric_limits<double>::quiet_NaN());
    hold.push_back({j, value});
  }
  AssemblyOptions ao;
  ao.tolerance = std::min(1e-12, scene_.solver.projection_tolerance);
  ConstraintWorkspace at0(model_);
  set_driver_motion(effects_, 0.0, at0);
  ao.drivers = at0.drivers;
  const AssemblyResult a = assemble_positions(model_, s.q, ao, hold);
  if (!a.converged) {
    const bool on_hold = a.worst_row >= model_.ncn();
    const std::string what = on_hold ? "the held coordinate of '" + model_.joints[hold[a.worst_row - model_.ncn()].joint].name + "'"
                                     : model_.row_labels[a.worst_row];
    const SourceLocation where = on_hold ? scene_.hold_where : scene_.model_where;
    throw InputError(where, "the initial state cannot be assembled: " + what + " stays violated by " + fmt(a.residual) +
                                " after " + std::to_string(a.iterations) + " damped Newton steps");
  }
  // Permanently redundant rows (planar loops written in 3D, Bricard's linkage) are switched off:
  // they are implied by the others, and keeping them makes Φ_q rank-deficient at every solution.
  set_redundant_rows(generic_rank(model_, s.q).redundant_rows);
  if (scene_.equilibrium.enabled) settle(s.q, at0.drivers);
  std::vector<CoordinateTarget> rates;
  for (const auto& [name, init] : scene_.initial)
    if (init.velocity) {
      const int j = model_.find_joint(name);
      if (j < 0 || !has_scalar_coordinate(model_.joints[j].type))
        throw InputError(init.where, "initial velocity for '" + name + "', which has no single coordinate");
      rates.push_back({j, *init.velocity});
    }
  const double vres = assemble_velocities(model_, s.q, rates, s.v, at0.drivers);
  if (!(vres <= 1e-8 * std::max(1.0, s.v.cwiseAbs().maxCoeff())))
    throw InputError(scene_.model_where, "the initial joint velocities contradict the constraints (residual " + fmt(vres) + ")");
  // A common translation of every body satisfies every constraint row (each primitive depends on
  // relative positions only) and changes no joint rate: it is added to the joint-rate solution.
  if (scene_.initial_velocity)
    for (int b = 0; b < model_.nb(); ++b) s.v.segment<3>(6 * b) += *scene_.initial_velocity;
  // What the force elements add at the start (force_element.hpp): rolling wheels, a controller's
  // integral.
  for (const ForceElement* el : force_elements_in_order())
    if (el->active(effects_)) el->start_velocities(model_, effects_, scene_, s.q, s.v);
  s.z = VecX::Zero(effects_.aux_size());
  for (const ForceElement* el : force_elements_in_order())
    if (el->active(effects_)) el->start_aux(model_, effects_, s.q, s.v, s.z);
  return s;
}

void Simulation::settle(VecX& q, const std::vector<DriverMotion>& drivers) {
  const ChassisRef chassis = make_chassis_ref(model_, scene_, scene_.equilibrium.where, "equilibrium");
  // The vehicle's equilibrium is neutral in x, y and yaw on a flat road: those are held.
  auto yaw_of = [&](const VecX& qq) {
    const Mat3 R = body_pose(qq, chassis.body).R * chassis.X_BC.R;
    return std::atan2(R(1, 0), R(0, 0));
  };
  std::vector<HeldScalar> held;
  const int b = chassis.body, n = model_.ngc();
  for (int axis = 0; axis < 2; ++axis)
    held.push_back({axis == 0 ? "chassis x" : "chassis y",
                    [=](const VecX& qq, Eigen::Matrix<double, 1, Eigen::Dynamic>* g) {
                      if (g) {
                        g->setZero(n);
                        (*g)(6 * b + axis) = 1.0;
                      }
                      return body_position(qq, b)(axis);
                    },
                    body_position(q, b)(axis)});
  held.push_back({"chassis yaw",
                  [=](const VecX& qq, Eigen::Matrix<double, 1, Eigen::Dynamic>* g) {
                    if (g) {
                      g->setZero(n);
                      // d(yaw) ≈ e_zᵀ A δθ' (exact at zero roll and pitch; Newton needs no more)
                      g->segment<3>(6 * b + 3) = (body_pose(qq, b).R.transpose() * Vec3::UnitZ()).transpose();
                    }
                    return yaw_of(qq);
                  },
                  yaw_of(q)});
  // Coordinates no force at rest depends on (a wheel's spin, force_element.hpp) are neutral too:
  // held where they are.
  std::vector<int> neutral;
  for (const ForceElement* el : force_elements_in_order())
    if (el->active(effects_)) el->add_neutral_joints(model_, effects_, neutral);
  for (const int j : neutral) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    held.push_back({"spin of " + model_.joints[j].name,
                    [this, j, n, nan](const VecX& qq, Eigen::Matrix<double, 1, Eigen::Dynamic>* g) {
                      Eigen::Matrix<double, 1, 6> gp, gs;
                      const double value = joint_coordinate(model_, j, qq, nan, &gp, &gs);
                      if (g) {
                        g->setZero(n);
                        if (model_.joints[j].body_p != kGround) g->segment<6>(6 * model_.joints[j].body_p) += gp;
                        if (model_.joints[j].body_s != kGround) g->segment<6>(6 * model_.joints[j].body_s) += gs;
                      }
                      return value;
                    },
                    joint_coordinate(model_, j, q, nan)});
  }
  EquilibriumOptions eo;
  const double weight = [&] {
    double m = 0.0;
    for (const Body& body : model_.bodies) m += body.mass;
    return m * std::max(scene_.gravity.norm(), 1e-3);
  }();
  eo.force_tolerance = scene_.equilibrium.tolerance * weight;
  eo.constraint_tolerance = std::min(1e-10, scene_.solver.projection_tolerance);
  eo.max_iterations = scene_.equilibrium.max_iterations;
  eo.active_rows.assign(model_.ncn(), 1);
  for (int r : redundant_) eo.active_rows[r] = 0;
  eo.drivers = drivers;
  const Effects rest = static_effects(effects_);
  equilibrium_ = solve_equilibrium(model_, rest, q, held, eo);
  if (!equilibrium_->converged)
    throw InputError(scene_.equilibrium.where, "the static equilibrium did not converge in " +
                                                   std::to_string(equilibrium_->iterations) + " Newton steps: residual force " +
                                                   fmt(equilibrium_->force_residual) + " N (coordinate " +
                                                   std::to_string(equilibrium_->worst_coordinate) + "), constraint " +
                                                   fmt(equilibrium_->constraint_residual));
}

void Simulation::set_redundant_rows(const std::vector<int>& rows) {
  redundant_ = rows;
  std::vector<char> active(model_.ncn(), 1);
  for (int r : redundant_) active[r] = 0;
  dynamics_->kkt().set_active_rows(active);
}

// The state of a started run.
struct Simulation::Run {
  explicit Run(const Model& model) : check_ws(model) {}
  RunResult res;
  std::unique_ptr<Integrator> integrator;
  OdeSystem sys;
  bool project = false;
  ProjectionWorkspace check_ws;  // π measured where nothing projects (baumgarte, none)
  VecX nu;
  double t = 0.0;
  VecX y;                        // (q, v, z) stacked
  State state;                   // the same, split, after each step
  struct Clock {
    OutputSink* sink;
    double period;
    long next;  // index of the next sample
  };
  std::vector<Clock> clocks;
  std::vector<OutputSink*> sinks;
  VecX qe, ve, ze;
  std::vector<double> breaks;  // input-table corners in (0, ∞): steps land on each
  size_t next_break = 0;
  VecX y_raw, f_raw;           // at a corner: the state the step reached, before the rates jump
  bool previous_singular = false;
  bool restart_pending = false;  // an input changed between steps
  bool finished = false;
  long factorizations0 = 0;
  std::chrono::steady_clock::time_point wall0;
  double cpu0 = 0.0;
  // accelerations() / multipliers(): a Dynamics of their own, evaluated once per step.
  std::unique_ptr<Dynamics> query;
  VecX vdot, lambda;
  long query_step = -1, steps = 0;
};

Simulation::~Simulation() = default;

void Simulation::require_run(const char* what) const {
  if (!run_) throw std::logic_error(std::string(what) + ": no run started (call start() first)");
}

const State& Simulation::state() const {
  require_run("state()");
  return run_->state;
}

const RunResult& Simulation::result() const {
  require_run("result()");
  return run_->res;
}

void Simulation::set_end_time(double t) {
  if (!(t >= 0.0) || !std::isfinite(t)) throw std::invalid_argument("end time " + fmt(t) + " is not a finite time >= 0");
  if (run_ && t < run_->t) throw std::invalid_argument("end time " + fmt(t) + " s is before the time reached, " + fmt(run_->t) + " s");
  end_time_ = t;
}

void Simulation::fail(const std::string& why) {
  Run& r = *run_;
  r.res.ok = false;
  r.res.failure = "t = " + fmt(r.t, 6) + " s: " + why;
}

void Simulation::start(const State& initial, const std::vector<OutputSink*>& sinks) {
  const int nq = model_.nq(), nv = model_.ngc(), nz = effects_.aux_size();
  if (initial.q.size() != nq || initial.v.size() != nv || (initial.z.size() != 0 && initial.z.size() != nz))
    throw std::invalid_argument("start: the state has " + std::to_string(initial.q.size()) + " positions and " +
                                std::to_string(initial.v.size()) + " velocities; the model needs " + std::to_string(nq) +
                                " (7 per body) and " + std::to_string(nv) + " (6 per body)");
  if (!initial.q.allFinite() || !initial.v.allFinite() || !initial.z.allFinite())
    throw std::invalid_argument("start: the state is not finite (NaN or infinity)");
  // The state's vectors are kept from one run to the next (same sizes, so the assignments below
  // reuse them): views handed out of state() (the Python module's numpy arrays) stay valid.
  State kept;
  if (run_) kept = std::move(run_->state);
  run_ = std::make_unique<Run>(model_);
  Run& r = *run_;
  r.state = std::move(kept);
  RunStats& st = r.res.stats;
  r.wall0 = std::chrono::steady_clock::now();
  r.cpu0 = cpu_seconds();
  r.factorizations0 = dynamics_->kkt().factorizations();

  IntegratorOptions io;
  io.rtol = io.atol = scene_.solver.tolerance;
  io.h0 = scene_.solver.step;
  if (scene_.solver.max_step > 0) io.h_max = scene_.solver.max_step;
  r.integrator = make_integrator(scene_.solver.integrator, io);
  r.sys.n = nq + nv + nz;
  r.sys.rhs = [this](double t, const VecX& y, VecX& ydot) { dynamics_->derivative(t, y, ydot); };
  r.project = method_ == Method::Mlp || method_ == Method::Lp;

  r.state.t = 0.0;
  r.state.q = initial.q;
  r.state.v = initial.v;
  if (initial.z.size() == nz)
    r.state.z = initial.z;
  else
    r.state.z.setZero(nz);
  r.y.resize(nq + nv + nz);
  r.y << r.state.q, r.state.v, r.state.z;
  st.energy_tracked = effects_.conservative();
  if (st.energy_tracked) st.energy_initial = st.energy_final = energy(r.state);
  set_driver_motion(effects_, 0.0, r.check_ws.constraints);
  evaluate_constraints(model_, r.state.q, r.check_ws.constraints, r.check_ws.phi, &r.check_ws.J);
  evaluate_velocity_rhs(model_, r.check_ws.constraints, r.nu);
  st.max_position_violation = r.check_ws.phi.cwiseAbs().sum();
  st.max_velocity_violation = (r.check_ws.J * r.state.v - r.nu).cwiseAbs().sum();

  r.sinks = sinks;
  for (OutputSink* s : sinks) r.clocks.push_back({s, s->period() > 0 ? s->period() : scene_.outputs.every, 0});
  for (double b : time_breakpoints(effects_))
    if (b > 0.0) r.breaks.push_back(b);
  try {
    r.integrator->accepted(r.sys, r.t, r.y);
    for (Run::Clock& c : r.clocks) {
      r.qe = r.y.head(nq);
      normalize_quaternions(r.qe, model_.nb());
      r.ve = r.y.segment(nq, nv);
      r.ze = r.y.tail(nz);
      if (c.sink->uses_accelerations())
        c.sink->sample_with_accelerations(0.0, r.qe, r.ve, r.ze, r.integrator->derivative().segment(nq, nv));
      else
        c.sink->sample(0.0, r.qe, r.ve, r.ze);
      c.next = 1;
    }
  } catch (const OutputError& e) {
    r.res.output_failed = true;
    fail(e.what());
  } catch (const IntegrationError& e) {
    fail(std::string("the integrator failed: ") + e.what());
  }
}

bool Simulation::step() {
  require_run("step()");
  return step_to(end_time_);
}

bool Simulation::advance_to(double t) {
  require_run("advance_to()");
  if (!std::isfinite(t)) throw std::invalid_argument("advance_to(" + fmt(t) + "): not a finite time");
  if (t < run_->t) throw std::invalid_argument("advance_to(" + fmt(t) + "): before the time reached, " + fmt(run_->t) + " s");
  if (t > end_time_) end_time_ = t;
  while (run_->t < t * (1 - 1e-12))
    if (!step_to(t)) return false;
  return run_->res.ok;
}

// Stage `integrate`: one accepted step ending on the next input corner or on `limit`.
bool Simulation::integrate(double limit, bool& at_break) {
  Run& r = *run_;
  const double t0 = r.t;
  while (r.next_break < r.breaks.size() && r.breaks[r.next_break] <= r.t * (1 + 1e-12)) ++r.next_break;
  // A corner counts before the end time (where the run stops anyway) and up to the step's limit.
  const bool have_break = r.next_break < r.breaks.size() && r.breaks[r.next_break] < end_time_ * (1 - 1e-12) &&
                          r.breaks[r.next_break] <= limit * (1 + 1e-12);
  const double target = have_break ? r.breaks[r.next_break] : limit;
  dynamics_->set_step_end_corner(have_break ? target : std::numeric_limits<double>::infinity());
  r.integrator->step(r.sys, r.t, r.y, target - r.t);
  at_break = have_break && target - r.t < 1e-12 * std::max(1.0, target);
  if (at_break) r.t = target;
  if (limit - r.t < 1e-12 * limit) r.t = limit;  // land exactly on the end time
  if (!(r.t > t0)) {
    fail("the step did not advance the time (t + h == t): the step size is below the resolution of t");
    return false;
  }
  // At a corner the projections below apply the jump of the drivers' rates: samples before
  // the corner are interpolated towards the state the step reached, before the jump.
  if (at_break) {
    r.y_raw = r.y;
    r.sys.rhs(r.t, r.y_raw, r.f_raw);
  }
  if (!r.y.allFinite()) {
    fail("the state is not finite (NaN or infinity)");
    return false;
  }
  return true;
}

// Stages `project_positions` and `project_velocities` (mlp, lp), or the measured π (others).
bool Simulation::project(VecX& q, VecX& v) {
  Run& r = *run_;
  RunStats& st = r.res.stats;
  const double t = r.t;
  if (!r.project) {
    set_driver_motion(effects_, t, r.check_ws.constraints);
    evaluate_constraints(model_, q, r.check_ws.constraints, r.check_ws.phi, &r.check_ws.J);
    evaluate_velocity_rhs(model_, r.check_ws.constraints, r.nu);
    st.max_position_violation = std::max(st.max_position_violation, r.check_ws.phi.cwiseAbs().sum());
    st.max_velocity_violation = std::max(st.max_velocity_violation, (r.check_ws.J * v - r.nu).cwiseAbs().sum());
    return true;
  }
  auto worst = [&](const ProjectionResult& p) { return p.worst_row >= 0 ? model_.row_labels[p.worst_row] : std::string("row"); };
  set_driver_motion(effects_, t, dynamics_->workspace().constraints);
  // The integrator's last stage was evaluated at the step's end (dopri5's FSAL stage): its
  // factorization serves the first Newton step of Eq. 17 (project_positions).
  const bool factorized = dynamics_->holds_factorization_at(r.y.head(model_.nq()));
  const ProjectionResult pp = project_positions(model_, q, dynamics_->kkt(), dynamics_->workspace(), projection_, factorized);
  ++st.position_projections;
  st.position_iterations += pp.iterations;
  st.projections_at_floor += pp.at_floor;
  if (!pp.converged) {
    // Every row is enforced here (projection.hpp): a stagnation is constraints that no nearby
    // pose meets — a driver or load pulling the mechanism past its reach, or a step too large.
    fail("position projection (Eq. 17) did not converge in " + std::to_string(pp.iterations) + " iterations: pi = " +
         fmt(pp.violation) + " (tolerance " + fmt(projection_.tolerance) + ", rounding floor " + fmt(pp.floor) +
         "), worst " + worst(pp) +
         (pp.stagnated ? "; pi stopped decreasing: no nearby pose meets the constraints (a driver or load pulling "
                         "the mechanism past its reach, or a step too large for the dynamics)"
                       : ""));
    return false;
  }
  const ProjectionResult pv = project_velocities(model_, q, v, dynamics_->kkt(), dynamics_->workspace(), projection_);
  dynamics_->factorized_at(q);
  st.velocity_iterations += pv.iterations;
  st.projections_at_floor += pv.at_floor;
  if (!pv.converged && !pv.released) {
    fail("velocity projection (Eq. 21) did not converge in " + std::to_string(pv.iterations) + " iterations: pi = " +
         fmt(pv.violation) + " (tolerance " + fmt(projection_.tolerance) + "), worst " + worst(pv));
    return false;
  }
  const bool singular = pv.released || (pv.converged && dynamics_->kkt().last_solve_released());
  if (singular) {
    ++st.singular_steps;
    if (!r.previous_singular) ++st.singular_passages;
    st.max_singular_velocity_violation = std::max(st.max_singular_velocity_violation, pv.violation);
  }
  r.previous_singular = singular;
  st.max_position_violation = std::max(st.max_position_violation, pp.violation);
  st.max_velocity_violation = std::max(st.max_velocity_violation, pv.violation);
  return true;
}

// Stage `sample`: the samples whose times fall in (t0, t], on each sink's clock.
void Simulation::sample(double t0, const VecX& y0, const VecX& f0, bool at_break) {
  Run& r = *run_;
  const int nq = model_.nq(), nv = model_.ngc(), nz = effects_.aux_size();
  const double t = r.t, T = end_time_;
  auto emit = [&](Run::Clock& c, double tt, const VecX& yy, const VecX& yydot) {
    r.qe = yy.head(nq);
    normalize_quaternions(r.qe, model_.nb());
    r.ve = yy.segment(nq, nv);
    r.ze = yy.tail(nz);
    if (c.sink->uses_accelerations())
      c.sink->sample_with_accelerations(tt, r.qe, r.ve, r.ze, yydot.segment(nq, nv));
    else
      c.sink->sample(tt, r.qe, r.ve, r.ze);
  };
  const VecX& f = r.integrator->derivative();
  for (Run::Clock& c : r.clocks)
    for (double tr = c.next * c.period; tr <= t * (1 + 1e-12) && tr <= T * (1 + 1e-12); tr = ++c.next * c.period)
      if (at_break && tr < t * (1 - 1e-12))
        emit(c, std::min(tr, T), hermite(tr, t0, y0, f0, t, r.y_raw, r.f_raw),
             c.sink->uses_accelerations() ? hermite_rate(tr, t0, y0, f0, t, r.y_raw, r.f_raw) : r.f_raw);
      else
        emit(c, std::min(tr, T), hermite(std::min(tr, t), t0, y0, f0, t, r.y, f),
             c.sink->uses_accelerations() ? hermite_rate(std::min(tr, t), t0, y0, f0, t, r.y, f) : f);
}

bool Simulation::step_to(double limit) {
  Run& r = *run_;
  if (!r.res.ok || r.finished || !(r.t < limit * (1 - 1e-12))) return false;
  if (stop_ && *stop_) {
    r.res.interrupted = true;
    fail("interrupted");
    return false;
  }
  RunStats& st = r.res.stats;
  const int nq = model_.nq(), nv = model_.ngc(), nz = effects_.aux_size();
  bool ok = false;
  try {
    if (r.restart_pending) {
      // An input set between steps: ẏ jumps here, as at a table's corner.
      r.integrator->restart(r.sys, r.t, r.y);
      r.restart_pending = false;
    }
    const double t0 = r.t;
    const VecX y0 = r.y, f0 = r.integrator->derivative();
    bool at_break = false;
    if (integrate(limit, at_break)) {
      VecX q = r.y.head(nq), v = r.y.segment(nq, nv);
      const VecX z = r.y.tail(nz);
      normalize_quaternions(q, model_.nb());
      if (project(q, v)) {
        r.y << q, v, z;
        dynamics_->set_step_end_corner(std::numeric_limits<double>::infinity());  // from here on: the motion after the corner
        // Stage `accelerations`: ẏ at the projected state.
        if (at_break)
          r.integrator->restart(r.sys, r.t, r.y);
        else
          r.integrator->accepted(r.sys, r.t, r.y);
        ++r.steps;
        if (st.energy_tracked) {
          r.state.q = q;
          r.state.v = v;
          st.energy_final = energy(r.state);
          st.max_energy_drift = std::max(st.max_energy_drift, std::abs(st.energy_final - st.energy_initial));
        }
        sample(t0, y0, f0, at_break);
        ok = true;
      }
    }
  } catch (const OutputError& e) {
    // A file that cannot be written, or a value that is not finite: the run stops, the rows
    // before stay valid.
    r.res.output_failed = true;
    fail(e.what());
  } catch (const IntegrationError& e) {
    std::string why = std::string("the integrator failed: ") + e.what();
    if (r.previous_singular) {
      // The last accepted step passed a singular pose: name the row that was most nearly dependent
      // there (the pivots of the factorization at that state, kkt.hpp).
      const VecX q = r.y.head(nq);
      set_driver_motion(effects_, r.t, r.check_ws.constraints);
      evaluate_constraints(model_, q, r.check_ws.constraints, r.check_ws.phi, &r.check_ws.J);
      KktSolver& kkt = dynamics_->kkt();
      kkt.factorize(r.check_ws.J, Regularization::Release);
      double ratio = 0.0;
      const int row = kkt.weakest_row(&ratio);
      if (row >= 0)
        why += "; the last accepted state is at a singular pose, where " + model_.row_labels[row] +
               " is nearly dependent on the other rows (relative pivot " + fmt(ratio, 3) +
               "): a driver or load pulling the mechanism to the limit of its reach, or a singular position";
    }
    fail(why);
  }
  r.state.t = r.t;
  r.state.q = r.y.head(nq);
  normalize_quaternions(r.state.q, model_.nb());
  r.state.v = r.y.segment(nq, nv);
  r.state.z = r.y.tail(nz);
  r.res.t_end = r.t;
  return ok;
}

RunResult Simulation::finish() {
  require_run("finish()");
  Run& r = *run_;
  RunStats& st = r.res.stats;
  if (!r.finished) {
    // The last sample at the time reached when a clock does not land on it (a period that does
    // not divide the duration).
    if (r.res.ok) {
      const double t = r.t;
      const int nq = model_.nq(), nv = model_.ngc(), nz = effects_.aux_size();
      try {
        for (Run::Clock& c : r.clocks)
          if (std::abs((c.next - 1) * c.period - t) > 1e-9 * t) {
            r.qe = r.y.head(nq);
            normalize_quaternions(r.qe, model_.nb());
            r.ve = r.y.segment(nq, nv);
            r.ze = r.y.tail(nz);
            const VecX& f = r.integrator->derivative();
            if (c.sink->uses_accelerations())
              c.sink->sample_with_accelerations(t, r.qe, r.ve, r.ze, f.segment(nq, nv));
            else
              c.sink->sample(t, r.qe, r.ve, r.ze);
          }
      } catch (const OutputError& e) {
        r.res.output_failed = true;
        fail(e.what());
      }
    }
    r.finished = true;
  }
  r.res.t_end = r.t;
  const IntegratorStats& is = r.integrator->stats();
  st.steps = is.steps;
  st.rejected_steps = is.rejected;
  st.rhs_evaluations = is.rhs_evaluations;
  st.jacobian_evaluations = is.jacobian_evaluations;
  st.newton_iterations = is.newton_iterations;
  st.factorizations = dynamics_->kkt().factorizations() - r.factorizations0;
  st.projection_iterations = st.position_iterations + st.velocity_iterations;
  for (OutputSink* sink : r.sinks) sink->flush();
  st.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r.wall0).count();
  st.cpu_time_s = cpu_seconds() - r.cpu0;
  return r.res;
}

RunResult Simulation::run(State& state, const std::vector<OutputSink*>& sinks,
                          const std::function<void(double, double)>& progress) {
  end_time_ = scene_.duration;
  start(state, sinks);
  double last_progress = 0.0;
  while (step_to(end_time_))
    if (progress) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_->wall0).count();
      if (wall - last_progress > 0.2) {
        progress(run_->t, wall);
        last_progress = wall;
      }
    }
  const RunResult res = finish();
  state = run_->state;
  return res;
}

const VecX& Simulation::accelerations() {
  require_run("accelerations()");
  Run& r = *run_;
  if (r.query_step != r.steps) {
    if (!r.query) {
      r.query = std::make_unique<Dynamics>(model_, effects_, linear_, gains_);
      std::vector<char> active(model_.ncn(), 1);
      for (int row : redundant_) active[row] = 0;
      r.query->kkt().set_active_rows(active);
    }
    r.query->accelerations(r.t, r.state.q, r.state.v, r.state.z, r.vdot, r.lambda);
    r.query_step = r.steps;
  }
  return r.vdot;
}

const VecX& Simulation::multipliers() {
  accelerations();
  return run_->lambda;
}

int Simulation::scalar_joint(const std::string& name, const char* what) const {
  const int j = model_.find_joint(name);
  if (j < 0 || !has_scalar_coordinate(model_.joints[j].type))
    throw std::invalid_argument(std::string(what) + ": '" + name + "' is not a revolute, continuous or prismatic joint or loop of " + model_.file);
  return j;
}

double Simulation::joint_position(const std::string& joint) {
  const int j = scalar_joint(joint, "joint_position");
  const State& s = state();
  const auto it = unwrap_.find(j);
  const double reference = it == unwrap_.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
  const double value = joint_coordinate_rates(model_, j, s.q, s.v, reference).value;
  if (model_.joints[j].type != JointType::Prismatic) unwrap_[j] = value;
  return value;
}

double Simulation::joint_velocity(const std::string& joint) {
  const int j = scalar_joint(joint, "joint_velocity");
  const State& s = state();
  return joint_coordinate_rates(model_, j, s.q, s.v, std::numeric_limits<double>::quiet_NaN()).rate;
}

Transform Simulation::link_pose(const std::string& link) const {
  const int l = model_.find_link(link);
  if (l < 0) throw std::invalid_argument("link_pose: '" + link + "' is not a link of " + model_.file);
  const Link& k = model_.links[l];
  return k.body == kGround ? k.X_BL : body_pose(state().q, k.body) * k.X_BL;
}

void Simulation::set_joint_effort(const std::string& joint, double effort) {
  const int j = scalar_joint(joint, "set_joint_effort");
  if (!std::isfinite(effort)) throw std::invalid_argument("set_joint_effort('" + joint + "'): the effort is not finite");
  auto it = input_loads_.find(j);
  if (it == input_loads_.end()) {
    JointLoad load;
    load.joint = j;
    effects_.loads.push_back(load);
    it = input_loads_.emplace(j, effects_.loads.size() - 1).first;
  }
  effects_.loads[it->second].effort = effort;
  if (run_) {
    run_->restart_pending = true;
    run_->res.stats.energy_tracked = false;  // a load does work
    run_->query_step = -1;
  }
}

void Simulation::set_driver(const std::string& driver, double value, double rate) {
  int d = -1;
  for (size_t k = 0; k < model_.drivers.size(); ++k)
    if (model_.drivers[k].name == driver) d = static_cast<int>(k);
  if (d < 0) throw std::invalid_argument("set_driver: '" + driver + "' is not a <driver> of " + model_.file);
  if (!std::isfinite(value) || !std::isfinite(rate)) throw std::invalid_argument("set_driver('" + driver + "'): the value or rate is not finite");
  DriverProfile& p = effects_.drivers[d];
  p.input = true;
  p.input_t0 = run_ ? run_->t : 0.0;
  p.input_value = value;
  p.input_rate = rate;
  if (run_) {
    run_->restart_pending = true;
    run_->res.stats.energy_tracked = false;  // a driver does work
    run_->query_step = -1;
  }
}

}  // namespace loopsim
