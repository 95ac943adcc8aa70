#include "solver/projection.hpp"

namespace loopsim {

namespace {

// Three iterations in a row without halving π.
bool stalled(const std::vector<double>& recent) {
  const size_t n = recent.size();
  if (n < 4) return false;
  for (size_t k = n - 3; k < n; ++k)
    if (recent[k] < 0.5 * recent[k - 1]) return false;
  return true;
}

double violation(const VecX& r, int* worst) {
  if (r.size() == 0) {
    *worst = -1;
    return 0.0;
  }
  Eigen::Index i;
  r.cwiseAbs().maxCoeff(&i);
  *worst = static_cast<int>(i);
  return r.cwiseAbs().sum();  // π, Eqs. 18 and 22
}

// π counts the rows the solver enforces: switched-off (redundant) rows are implied by the others.
void mask(VecX& r, const std::vector<char>& active) {
  for (int i = 0; i < r.size(); ++i)
    if (!active[i]) r(i) = 0.0;
}

// The stopping test of both iterations, on the residual r (Φ or Φ̇) of the current iterate:
// converged (π ≤ tolerance), stagnated, out of iterations, or not finite. Records π.
bool stop(VecX& r, const std::vector<char>& active, const ProjectionOptions& options, std::vector<double>& recent,
          ProjectionResult& res) {
  mask(r, active);
  res.violation = violation(r, &res.worst_row);
  if (options.record_history) res.history.push_back(res.violation);
  if ((res.converged = res.violation <= options.tolerance)) return true;
  recent.push_back(res.violation);
  if ((res.stagnated = stalled(recent))) return true;
  return res.iterations >= options.max_iterations || !std::isfinite(res.violation);
}

void multiply_M(const Model& model, const VecX& x, VecX& out) {
  out.resize(x.size());
  for (int b = 0; b < model.nb(); ++b) {
    out.segment<3>(6 * b) = model.bodies[b].mass * x.segment<3>(6 * b);
    out.segment<3>(6 * b + 3) = model.bodies[b].inertia * x.segment<3>(6 * b + 3);
  }
}

}  // namespace

VecX position_difference(const VecX& q, const VecX& q0) {
  const int nb = static_cast<int>(q.size() / 7);
  VecX d(6 * nb);
  for (int b = 0; b < nb; ++b) {
    d.segment<3>(6 * b) = body_position(q, b) - body_position(q0, b);
    const Eigen::AngleAxisd aa(body_quaternion(q0, b).normalized().conjugate() * body_quaternion(q, b).normalized());
    double angle = aa.angle();
    Vec3 axis = aa.axis();
    if (angle > M_PI) angle -= 2.0 * M_PI;  // shortest rotation
    d.segment<3>(6 * b + 3) = angle * axis;
  }
  return d;
}

ProjectionResult project_positions(const Model& model, VecX& q, KktSolver& kkt, ProjectionWorkspace& ws,
                                   const ProjectionOptions& options) {
  ProjectionResult res;
  const VecX q0 = q;
  VecX lambda = VecX::Zero(model.ncn());
  VecX top, dx, y;
  std::vector<double> recent;
  for (;;) {
    evaluate_constraints(model, q, ws.constraints, ws.phi, &ws.J);
    if (stop(ws.phi, kkt.active_rows(), options, recent, res)) return res;
    kkt.factorize(ws.J);
    multiply_M(model, position_difference(q, q0), top);
    if (options.method == ProjectionMethod::Lp) top.noalias() += ws.J.transpose() * lambda;  // Eq. 17-a
    kkt.solve(-top, -ws.phi, dx, y);
    if (options.method == ProjectionMethod::Lp) lambda += y;  // y is δλ
    apply_increment(q, dx);
    ++res.iterations;
  }
}

ProjectionResult project_velocities(const Model& model, const VecX& q, VecX& v, KktSolver& kkt,
                                    ProjectionWorkspace& ws, const ProjectionOptions& options) {
  ProjectionResult res;
  evaluate_constraints(model, q, ws.constraints, ws.phi, &ws.J);
  kkt.factorize(ws.J);  // also what Eq. 23 needs at q
  const VecX v0 = v;
  VecX lambda = VecX::Zero(model.ncn());
  VecX top, dv, y, phidot, nu;
  evaluate_velocity_rhs(model, ws.constraints, nu);  // Φ_q v = ν (drivers: ḟ(t))
  std::vector<double> recent;
  for (;;) {
    phidot.noalias() = ws.J * v;
    phidot -= nu;
    if (stop(phidot, kkt.active_rows(), options, recent, res)) return res;
    multiply_M(model, v - v0, top);
    if (options.method == ProjectionMethod::Lp) top.noalias() += ws.J.transpose() * lambda;  // Eq. 21-a
    kkt.solve(-top, -phidot, dv, y);
    if (options.method == ProjectionMethod::Lp) lambda += y;
    v += dv;
    ++res.iterations;
  }
}

}  // namespace loopsim
