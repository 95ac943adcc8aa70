#include "solver/assembly.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <limits>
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

namespace {

// Φ stacked with the held coordinates' residuals; the Jacobian likewise (dense).
class Residual {
 public:
  Residual(const Model& m, const std::vector<CoordinateTarget>& hold)
      : m_(m), hold_(hold), J_(make_constraint_jacobian(m)) {}
  void operator()(const VecX& q, ConstraintWorkspace& ws, VecX& r, MatX* Jd) {
    evaluate_constraints(m_, q, ws, phi_, Jd ? &J_ : nullptr);
    r.resize(m_.ncn() + static_cast<int>(hold_.size()));
    r.head(m_.ncn()) = phi_;
    if (Jd) {
      Jd->setZero(r.size(), m_.ngc());
      Jd->topRows(m_.ncn()) = MatX(J_);
    }
    for (size_t k = 0; k < hold_.size(); ++k) {
      const int row = m_.ncn() + static_cast<int>(k);
      const Joint& j = m_.joints[hold_[k].joint];
      Eigen::Matrix<double, 1, 6> gp, gs;
      r(row) = joint_coordinate(m_, hold_[k].joint, q, hold_[k].value, &gp, &gs) - hold_[k].value;
      if (Jd) {
        if (j.body_p != kGround) Jd->block<1, 6>(row, 6 * j.body_p) += gp;
        if (j.body_s != kGround) Jd->block<1, 6>(row, 6 * j.body_s) += gs;
      }
    }
  }

 private:
  const Model& m_;
  const std::vector<CoordinateTarget>& hold_;
  RowSparse J_;
  VecX phi_;
};

}  // namespace

AssemblyResult assemble_positions(const Model& model, VecX& q, const AssemblyOptions& options,
                                  const std::vector<CoordinateTarget>& hold) {
  AssemblyResult res;
  ConstraintWorkspace ws(model);
  if (!options.drivers.empty()) ws.drivers = options.drivers;
  Residual residual(model, hold);
  MatX Jd;
  VecX phi, phi_trial;
  residual(q, ws, phi, &Jd);
  res.residual = max_abs(phi, &res.worst_row);
  if (phi.size() == 0 || res.residual <= options.tolerance) {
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
    const MatX JW = Jd * w_inv.asDiagonal();
    MatX A = JW * Jd.transpose();
    const double scale = std::max(A.diagonal().maxCoeff(), 1e-300);
    A.diagonal().array() += mu * scale;
    const VecX y = A.ldlt().solve(phi);
    const VecX dq = -(JW.transpose() * y);
    VecX q_trial = q;
    apply_increment(q_trial, dq);
    ConstraintWorkspace ws_trial = ws;
    residual(q_trial, ws_trial, phi_trial, nullptr);
    const double f = phi.squaredNorm(), f_trial = phi_trial.squaredNorm();
    // Gain ratio: actual over predicted decrease of ½‖Φ‖² for the damped linear model.
    const VecX lin = phi + Jd * dq;
    const double predicted = f - lin.squaredNorm();
    const double rho = predicted > 0 ? (f - f_trial) / predicted : -1.0;
    if (f_trial < f && rho > 0) {
      q = q_trial;
      ws = ws_trial;
      residual(q, ws, phi, &Jd);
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
      if (!options.drivers.empty()) ws.drivers = options.drivers;
      residual(q, ws, phi, &Jd);
      res.residual = max_abs(phi, &res.worst_row);
      best = res.residual;
      since_progress = 0;
      mu = 1e-3;
      nu = 2.0;
    }
  }
  return res;
}

double assemble_velocities(const Model& model, const VecX& q, const std::vector<CoordinateTarget>& rates, VecX& v,
                           const std::vector<DriverMotion>& drivers) {
  const int n = model.ngc(), m = model.ncn() + static_cast<int>(rates.size());
  v = VecX::Zero(n);
  if (m == 0 || n == 0) return 0.0;
  ConstraintWorkspace ws(model);
  if (!drivers.empty()) ws.drivers = drivers;
  RowSparse J = make_constraint_jacobian(model);
  VecX phi, nu;
  evaluate_constraints(model, q, ws, phi, &J);
  evaluate_velocity_rhs(model, ws, nu);
  MatX A = MatX::Zero(m, n);
  VecX b = VecX::Zero(m);
  b.head(model.ncn()) = nu;
  A.topRows(model.ncn()) = MatX(J);
  for (size_t k = 0; k < rates.size(); ++k) {
    const int row = model.ncn() + static_cast<int>(k);
    const Joint& j = model.joints[rates[k].joint];
    Eigen::Matrix<double, 1, 6> gp, gs;
    joint_coordinate(model, rates[k].joint, q, std::numeric_limits<double>::quiet_NaN(), &gp, &gs);
    if (j.body_p != kGround) A.block<1, 6>(row, 6 * j.body_p) += gp;
    if (j.body_s != kGround) A.block<1, 6>(row, 6 * j.body_s) += gs;
    b(row) = rates[k].value;
  }
  // Least kinetic energy with the diagonal of M: v = D^{-1/2} w, w the minimum-norm solution of
  // A D^{-1/2} w = b (exact for principal-axis inertias; any J' gives a consistent v all the same).
  VecX s(n);
  for (int i = 0; i < model.nb(); ++i) {
    const Body& body = model.bodies[i];
    s.segment<3>(6 * i).setConstant(1.0 / std::sqrt(body.mass));
    for (int k = 0; k < 3; ++k) s(6 * i + 3 + k) = 1.0 / std::sqrt(std::max(body.inertia(k, k), 1e-300));
  }
  const MatX As = A * s.asDiagonal();
  Eigen::CompleteOrthogonalDecomposition<MatX> cod(As);
  cod.setThreshold(1e-10);
  v = s.asDiagonal() * cod.solve(b);
  return (A * v - b).cwiseAbs().maxCoeff();
}

}  // namespace loopsim
