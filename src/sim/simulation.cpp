#include "sim/simulation.hpp"

#include <limits>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <sstream>

#include "dynamics/kinematics.hpp"
#include "solver/assembly.hpp"
#include "solver/equilibrium.hpp"
#include "solver/mobility.hpp"

namespace loopsim {

Method method_from_string(const std::string& s) {
  if (s == "mlp") return Method::Mlp;
  if (s == "lp") return Method::Lp;
  if (s == "baumgarte") return Method::Baumgarte;
  if (s == "none") return Method::None;
  throw std::invalid_argument("unknown method '" + s + "'");
}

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
    : model_(model), scene_(scene), effects_(make_effects(model, scene)), method_(method_from_string(scene.solver.method)) {
  if (model.nb() == 0)
    throw InputError(scene.model_where, "model " + model.file + " has no moving body: every link is welded to the ground (fixed joints only); there is nothing to simulate");
  BaumgarteGains gains;
  gains.enabled = method_ == Method::Baumgarte;
  gains.alpha = scene.solver.baumgarte_alpha;
  gains.beta = scene.solver.baumgarte_beta;
  const LinearSolverKind linear = scene.solver.linear == "schur" ? LinearSolverKind::Schur : LinearSolverKind::Augmented;
  dynamics_ = std::make_unique<Dynamics>(model_, effects_, linear, gains);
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
  // Spinning wheels start rolling (κ = 0): Ω = V·e_x / r about the spin axis through the wheel
  // centre C (r = |P − C|, the loaded radius tire_contact takes as the rolling radius); a rotation
  // about the spin axis changes only the spin joint's rate.
  if (scene_.initial_velocity && effects_.tires)
    for (int k = 0; k < static_cast<int>(model_.tires.size()); ++k) {
      if (!effects_.tires->units[k].spins()) continue;
      const TireContact c = tire_contact(model_, *effects_.tires, k, s.q, s.v, 0.0);
      if (!c.in_contact) continue;
      const Tire& tire = model_.tires[k];
      const Transform X = body_pose(s.q, tire.body);
      const Vec3 C = X * tire.center, a = X.R * tire.axis;
      const double spin = scene_.initial_velocity->dot(c.e_x) / (c.point - C).norm();
      s.v.segment<3>(6 * tire.body + 3) += X.R.transpose() * (spin * a);
      s.v.segment<3>(6 * tire.body) += (spin * a).cross(X.p - C);
    }
  s.z = VecX::Zero(effects_.aux_size());
  if (effects_.speed_control && effects_.speed_control->ki > 0 && effects_.tires) {
    // Start the integral where the controller balances the rolling resistance, so that a run at
    // constant speed starts without a controller transient.
    double resistance = 0.0;
    for (int k = 0; k < static_cast<int>(model_.tires.size()); ++k) {
      const TireContact c = tire_contact(model_, *effects_.tires, k, s.q, s.v, 0.0);
      resistance -= effects_.tires->units[k].spins() ? c.rolling_resistance : c.force.fx;
    }
    s.z(0) = resistance / (effects_.speed_control->total_mass * effects_.speed_control->ki);
  }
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
  // A spinning wheel's spin is neutral too (no force depends on its angle): held where it is.
  if (effects_.tires)
    for (const TireUnit& u : effects_.tires->units) {
      if (u.spin_joint < 0) continue;
      const int j = u.spin_joint;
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

RunResult Simulation::run(State& state, const std::vector<OutputSink*>& sinks,
                          const std::function<void(double, double)>& progress) {
  RunResult res;
  RunStats& st = res.stats;
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = cpu_seconds();
  const int nq = model_.nq(), nv = model_.ngc(), nz = effects_.aux_size();
  const long factorizations0 = dynamics_->kkt().factorizations();

  IntegratorOptions io;
  io.rtol = io.atol = scene_.solver.tolerance;
  io.h0 = scene_.solver.step;
  if (scene_.solver.max_step > 0) io.h_max = scene_.solver.max_step;
  auto integrator = make_integrator(scene_.solver.integrator, io);
  OdeSystem sys;
  sys.n = nq + nv + nz;
  sys.rhs = [&](double t, const VecX& y, VecX& ydot) { dynamics_->derivative(t, y, ydot); };

  const bool project = method_ == Method::Mlp || method_ == Method::Lp;
  ProjectionWorkspace check_ws(model_);
  VecX nu;
  auto measure = [&](double tt, const VecX& q, const VecX& v) {
    set_driver_motion(effects_, tt, check_ws.constraints);
    evaluate_constraints(model_, q, check_ws.constraints, check_ws.phi, &check_ws.J);
    evaluate_velocity_rhs(model_, check_ws.constraints, nu);
    st.max_position_violation = std::max(st.max_position_violation, check_ws.phi.cwiseAbs().sum());
    st.max_velocity_violation = std::max(st.max_velocity_violation, (check_ws.J * v - nu).cwiseAbs().sum());
  };

  double t = 0.0;
  if (state.z.size() != nz) state.z = VecX::Zero(nz);
  VecX y(nq + nv + nz);
  y << state.q, state.v, state.z;
  st.energy_tracked = effects_.conservative();
  if (st.energy_tracked) st.energy_initial = st.energy_final = energy(state);
  measure(0.0, state.q, state.v);

  const double T = scene_.duration;
  struct Clock {
    OutputSink* sink;
    double period;
    long next;  // index of the next sample
  };
  std::vector<Clock> clocks;
  for (OutputSink* s : sinks) clocks.push_back({s, s->period() > 0 ? s->period() : scene_.outputs.every, 0});
  VecX qe, ve, ze;
  // yydot: ẏ at the sample (for sinks that use the accelerations).
  auto emit = [&](Clock& c, double tt, const VecX& yy, const VecX& yydot) {
    qe = yy.head(nq);
    normalize_quaternions(qe, model_.nb());
    ve = yy.segment(nq, nv);
    ze = yy.tail(nz);
    if (c.sink->uses_accelerations())
      c.sink->sample_with_accelerations(tt, qe, ve, ze, yydot.segment(nq, nv));
    else
      c.sink->sample(tt, qe, ve, ze);
  };
  auto worst = [&](const ProjectionResult& p) { return p.worst_row >= 0 ? model_.row_labels[p.worst_row] : std::string("row"); };
  bool previous_singular = false;
  auto fail = [&](const std::string& why) {
    res.ok = false;
    res.failure = "t = " + fmt(t, 6) + " s: " + why;
  };

  try {
    integrator->accepted(sys, t, y);
    for (Clock& c : clocks) {
      emit(c, 0.0, y, integrator->derivative());
      c.next = 1;
    }
    double last_progress = 0.0;
    // Input-table corners inside (0, T): the steps land on each (see time_breakpoints).
    std::vector<double> breaks;
    for (double b : time_breakpoints(effects_))
      if (b > 0.0 && b < T * (1 - 1e-12)) breaks.push_back(b);
    size_t next_break = 0;
    VecX y_raw, f_raw;
    while (t < T * (1 - 1e-12)) {
      if (stop_ && *stop_) {
        res.interrupted = true;
        fail("interrupted");
        break;
      }
      const double t0 = t;
      const VecX y0 = y, f0 = integrator->derivative();
      while (next_break < breaks.size() && breaks[next_break] <= t * (1 + 1e-12)) ++next_break;
      const double target = next_break < breaks.size() ? breaks[next_break] : T;
      dynamics_->set_step_end_corner(next_break < breaks.size() ? target : std::numeric_limits<double>::infinity());
      integrator->step(sys, t, y, target - t);
      const bool at_break = next_break < breaks.size() && target - t < 1e-12 * std::max(1.0, target);
      if (at_break) t = target;
      if (T - t < 1e-12 * T) t = T;  // land exactly on the end time
      if (!(t > t0)) {
        fail("the step did not advance the time (t + h == t): the step size is below the resolution of t");
        break;
      }
      // At a corner the projections below apply the jump of the drivers' rates: samples before
      // the corner are interpolated towards the state the step reached, before the jump.
      if (at_break) {
        y_raw = y;
        sys.rhs(t, y_raw, f_raw);
      }
      if (!y.allFinite()) {
        fail("the state is not finite (NaN or infinity)");
        break;
      }
      VecX q = y.head(nq), v = y.segment(nq, nv);
      const VecX z = y.tail(nz);
      normalize_quaternions(q, model_.nb());
      if (project) {
        set_driver_motion(effects_, t, dynamics_->workspace().constraints);
        const ProjectionResult pp = project_positions(model_, q, dynamics_->kkt(), dynamics_->workspace(), projection_);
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
          break;
        }
        const ProjectionResult pv = project_velocities(model_, q, v, dynamics_->kkt(), dynamics_->workspace(), projection_);
        dynamics_->factorized_at(q);
        st.velocity_iterations += pv.iterations;
        st.projections_at_floor += pv.at_floor;
        if (!pv.converged && !pv.released) {
          fail("velocity projection (Eq. 21) did not converge in " + std::to_string(pv.iterations) + " iterations: pi = " +
               fmt(pv.violation) + " (tolerance " + fmt(projection_.tolerance) + "), worst " + worst(pv));
          break;
        }
        const bool singular = pv.released || (pv.converged && dynamics_->kkt().last_solve_released());
        if (singular) {
          ++st.singular_steps;
          if (!previous_singular) ++st.singular_passages;
          st.max_singular_velocity_violation = std::max(st.max_singular_velocity_violation, pv.violation);
        }
        previous_singular = singular;
        st.max_position_violation = std::max(st.max_position_violation, pp.violation);
        st.max_velocity_violation = std::max(st.max_velocity_violation, pv.violation);
      } else {
        measure(t, q, v);
      }
      y << q, v, z;
      dynamics_->set_step_end_corner(std::numeric_limits<double>::infinity());  // from here on: the motion after the corner
      if (at_break)
        integrator->restart(sys, t, y);
      else
        integrator->accepted(sys, t, y);
      if (st.energy_tracked) {
        state.q = q;
        state.v = v;
        st.energy_final = energy(state);
        st.max_energy_drift = std::max(st.max_energy_drift, std::abs(st.energy_final - st.energy_initial));
      }
      // Samples whose times fall in (t0, t], on each sink's clock.
      for (Clock& c : clocks)
        for (double tr = c.next * c.period; tr <= t * (1 + 1e-12) && tr <= T * (1 + 1e-12); tr = ++c.next * c.period)
          if (at_break && tr < t * (1 - 1e-12))
            emit(c, std::min(tr, T), hermite(tr, t0, y0, f0, t, y_raw, f_raw),
                 c.sink->uses_accelerations() ? hermite_rate(tr, t0, y0, f0, t, y_raw, f_raw) : f_raw);
          else
            emit(c, std::min(tr, T), hermite(std::min(tr, t), t0, y0, f0, t, y, integrator->derivative()),
                 c.sink->uses_accelerations() ? hermite_rate(std::min(tr, t), t0, y0, f0, t, y, integrator->derivative())
                                              : integrator->derivative());
      if (progress) {
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        if (wall - last_progress > 0.2) {
          progress(t, wall);
          last_progress = wall;
        }
      }
    }
    // The last sample at T when a clock does not divide the duration.
    for (Clock& c : clocks)
      if (res.ok && std::abs((c.next - 1) * c.period - T) > 1e-9 * T) emit(c, T, y, integrator->derivative());
  } catch (const OutputError& e) {
    // A file that cannot be written, or a value that is not finite: the run stops, the rows
    // before stay valid.
    res.output_failed = true;
    fail(e.what());
  } catch (const IntegrationError& e) {
    std::string why = std::string("the integrator failed: ") + e.what();
    if (previous_singular) {
      // The last accepted step passed a singular pose: name the row that was most nearly dependent
      // there (the pivots of the factorization at that state, kkt.hpp).
      const VecX q = y.head(nq);
      set_driver_motion(effects_, t, check_ws.constraints);
      evaluate_constraints(model_, q, check_ws.constraints, check_ws.phi, &check_ws.J);
      KktSolver& kkt = dynamics_->kkt();
      kkt.factorize(check_ws.J, Regularization::Release);
      double ratio = 0.0;
      const int row = kkt.weakest_row(&ratio);
      if (row >= 0)
        why += "; the last accepted state is at a singular pose, where " + model_.row_labels[row] +
               " is nearly dependent on the other rows (relative pivot " + fmt(ratio, 3) +
               "): a driver or load pulling the mechanism to the limit of its reach, or a singular position";
    }
    fail(why);
  }
  state.t = t;
  state.q = y.head(nq);
  normalize_quaternions(state.q, model_.nb());
  state.v = y.segment(nq, nv);
  state.z = y.tail(nz);
  res.t_end = t;
  const IntegratorStats& is = integrator->stats();
  st.steps = is.steps;
  st.rejected_steps = is.rejected;
  st.rhs_evaluations = is.rhs_evaluations;
  st.jacobian_evaluations = is.jacobian_evaluations;
  st.newton_iterations = is.newton_iterations;
  st.factorizations = dynamics_->kkt().factorizations() - factorizations0;
  st.projection_iterations = st.position_iterations + st.velocity_iterations;
  for (OutputSink* sink : sinks) sink->flush();
  st.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  st.cpu_time_s = cpu_seconds() - cpu0;
  return res;
}

}  // namespace loopsim
