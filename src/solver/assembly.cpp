#include "solver/assembly.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "dynamics/constraints.hpp"
#include "model/state.hpp"
#include "solver/perturbation.hpp"

namespace loopsim {

double characteristic_length(const Model& model) {
  double L = 0.0;
  for (const auto& t : model.terms) L = std::max({L, t.s_i.norm(), t.s_j.norm(), t.length});
  return L > 1e-9 ? L : 1.0;
}

namespace {
double max_abs(const VecX& v, int* where = nullptr) {
  if (v.size() == 0) {
    if (where) *where = -1;
    return 0.0;
  }
  Eigen::Index i;
  const double m = v.cwiseAbs().maxCoeff(&i);
  if (where) *where = static_cast<int>(i);
  return m;
}
}  // namespace

AssemblyResult assemble_positions(const Model& model, VecX& q, const AssemblyOptions& options) {
  AssemblyResult res;
  ConstraintWorkspace ws(model);
  RowSparse J = make_constraint_jacobian(model);
  VecX phi, phi_trial;
  evaluate_constraints(model, q, ws, phi, &J);
  res.residual = max_abs(phi, &res.worst_row);
  if (model.ncn() == 0 || res.residual <= options.tolerance) {
    res.converged = true;
    return res;
  }
  const double L = characteristic_length(model);
  VecX w_inv(model.ngc());  // W⁻¹ diagonal
  for (int b = 0; b < model.nb(); ++b) w_inv.segment<6>(6 * b) << 1, 1, 1, 1 / (L * L), 1 / (L * L), 1 / (L * L);
  Perturbation perturb(0x5eed1234u);

  double mu = 1e-3, nu = 2.0;
  int since_progress = 0;
  double best = res.residual;
  for (res.iterations = 0; res.iterations < options.max_iterations; ++res.iterations) {
    const MatX Jd(J);
    const MatX JW = Jd * w_inv.asDiagonal();
    MatX A = JW * Jd.transpose();
    const double scale = std::max(A.diagonal().maxCoeff(), 1e-300);
    A.diagonal().array() += mu * scale;
    const VecX y = A.ldlt().solve(phi);
    const VecX dq = -(JW.transpose() * y);
    VecX q_trial = q;
    apply_increment(q_trial, dq);
    ConstraintWorkspace ws_trial = ws;
    evaluate_constraints(model, q_trial, ws_trial, phi_trial, nullptr);
    const double f = phi.squaredNorm(), f_trial = phi_trial.squaredNorm();
    // Gain ratio: actual over predicted decrease of ½‖Φ‖² for the damped linear model.
    const VecX lin = phi + Jd * dq;
    const double predicted = f - lin.squaredNorm();
    const double rho = predicted > 0 ? (f - f_trial) / predicted : -1.0;
    if (f_trial < f && rho > 0) {
      q = q_trial;
      ws = ws_trial;
      evaluate_constraints(model, q, ws, phi, &J);
      mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
      mu = std::max(mu, 1e-15);
      nu = 2.0;
      res.residual = max_abs(phi, &res.worst_row);
      if (res.residual <= options.tolerance) {
        res.converged = true;
        ++res.iterations;
        return res;
      }
    } else {
      mu *= nu;
      nu *= 2.0;
    }
    if (res.residual < 0.5 * best) {
      best = res.residual;
      since_progress = 0;
    } else if (++since_progress > 40 || mu > 1e12) {
      if (res.restarts >= options.max_restarts) break;
      ++res.restarts;
      perturb.apply(q, model.nb(), 0.05 * L, 0.05);
      ws = ConstraintWorkspace(model);
      evaluate_constraints(model, q, ws, phi, &J);
      res.residual = max_abs(phi, &res.worst_row);
      best = res.residual;
      since_progress = 0;
      mu = 1e-3;
      nu = 2.0;
    }
  }
  return res;
}

}  // namespace loopsim
