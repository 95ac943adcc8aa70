#include "solver/projection.hpp"

#include "solver/assembly.hpp"
#include "common/numerics.hpp"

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

// Σ_r γ_k (Σ_k |Φ_q,rk||v_k| + |ν_r|): the rounding floor of π for Φ_q v − ν (header). k: the
// products of the row, ν, and the rounding of the Jacobian entries themselves (a rotation matrix, 10,
// and a cross product, 3).
double velocity_floor(const Model& model, const RowSparse& J, const VecX& v, const VecX& nu, const std::vector<char>& active) {
  double f = 0.0;
  const double* jv = J.valuePtr();
  for (int r = 0; r < J.rows(); ++r) {
    if (!active[r]) continue;
    double m = std::abs(nu(r));
    for (int k = model.row_ptr[r]; k < model.row_ptr[r + 1]; ++k) {
      const int b = model.row_bodies[k];
      const double* g = jv + J.outerIndexPtr()[r] + 6 * (k - model.row_ptr[r]);
      for (int c = 0; c < 6; ++c) m += std::abs(g[c] * v(6 * b + c));
    }
    f += numerics::gamma(6 * (model.row_ptr[r + 1] - model.row_ptr[r]) + 1 + 13) * m;
  }
  return f;
}

// The stopping test of both iterations, on the residual r (Φ or Φ̇) of the current iterate (header):
// at least one iteration, then π ≤ tolerance + floor (the floor, computed only when the tolerance
// alone is not met), or stagnated, out of iterations, or not finite. Records π.
template <class Floor>
bool stop(VecX& r, const std::vector<char>& active, const ProjectionOptions& options, std::vector<double>& recent,
          ProjectionResult& res, const Floor& floor) {
  mask(r, active);
  res.violation = violation(r, &res.worst_row);
  if (options.record_history) res.history.push_back(res.violation);
  if (!std::isfinite(res.violation)) return true;
  if (res.iterations >= 1) {
    if ((res.converged = res.violation <= options.tolerance)) return true;
    res.floor = floor();
    if ((res.converged = res.at_floor = res.violation <= options.tolerance + res.floor)) return true;
  }
  recent.push_back(res.violation);
  if ((res.stagnated = stalled(recent))) return true;
  return res.iterations >= options.max_iterations;
}

}  // namespace

ProjectionWorkspace::ProjectionWorkspace(const Model& model)
    : constraints(model), J(make_constraint_jacobian(model)), length(characteristic_length(model)) {}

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
                                   const ProjectionOptions& options, bool factorized) {
  ProjectionResult res;
  const VecX q0 = q;
  VecX lambda = VecX::Zero(model.ncn());
  VecX top, dx, y, rounding;
  std::vector<double> recent;
  auto floor = [&] {
    evaluate_constraint_rounding(model, q, ws.constraints, rounding);
    mask(rounding, kkt.active_rows());
    return rounding.sum();
  };
  for (;;) {
    evaluate_constraints(model, q, ws.constraints, ws.phi, &ws.J);
    if (stop(ws.phi, kkt.active_rows(), options, recent, res, floor)) return res;
    // Only a factorization of ws.J itself: solve() refines against the matrix it was factored from.
    const bool reuse = factorized && res.iterations == 0 && kkt.factored_jacobian() == &ws.J;
    if (!reuse) kkt.factorize(ws.J, Regularization::Exact);
    multiply_mass(model, position_difference(q, q0), top);
    if (options.method == ProjectionMethod::Lp) top.noalias() += ws.J.transpose() * lambda;  // Eq. 17-a
    kkt.solve(-top, -ws.phi, dx, y);
    if (reuse && kkt.last_solve_released()) {
      kkt.factorize(ws.J, Regularization::Exact);
      kkt.solve(-top, -ws.phi, dx, y);
    }
    if (options.method == ProjectionMethod::Lp) lambda += y;  // y is δλ
    apply_increment(q, dx);
    ++res.iterations;
  }
}

ProjectionResult project_velocities(const Model& model, const VecX& q, VecX& v, KktSolver& kkt,
                                    ProjectionWorkspace& ws, const ProjectionOptions& options) {
  ProjectionResult res;
  evaluate_constraints(model, q, ws.constraints, ws.phi, &ws.J);
  kkt.factorize(ws.J, Regularization::Release);  // also what Eq. 23 needs at q
  const VecX v0 = v;
  VecX lambda = VecX::Zero(model.ncn());
  VecX top, dv, y, phidot, nu;
  evaluate_velocity_rhs(model, ws.constraints, nu);  // Φ_q v = ν (drivers: ḟ(t))
  std::vector<double> recent;
  auto floor = [&] { return velocity_floor(model, ws.J, v, nu, kkt.active_rows()); };
  for (;;) {
    phidot.noalias() = ws.J * v;
    phidot -= nu;
    if (stop(phidot, kkt.active_rows(), options, recent, res, floor)) {
      // Linear problem: a stagnation above the floor is the part in released directions (header).
      res.released = res.stagnated;
      return res;
    }
    multiply_mass(model, v - v0, top);
    if (options.method == ProjectionMethod::Lp) top.noalias() += ws.J.transpose() * lambda;  // Eq. 21-a
    kkt.solve(-top, -phidot, dv, y);
    if (options.method == ProjectionMethod::Lp) lambda += y;
    v += dv;
    ++res.iterations;
  }
}

}  // namespace loopsim
