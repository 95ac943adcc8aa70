#include "solver/dynamics.hpp"

namespace loopsim {

Dynamics::Dynamics(const Model& model, const Effects& effects, LinearSolverKind linear, BaumgarteGains baumgarte)
    : model_(model), effects_(effects), kkt_(model, linear), ws_(model), baumgarte_(baumgarte) {}

void Dynamics::accelerations(double t, const VecX& q, const VecX& v, const VecX& z, VecX& vdot, VecX& lambda) {
  ++evaluations_;
  set_driver_motion(effects_, t, ws_.constraints, t >= corner_ * (1 - 1e-12));
  const bool cached = cached_q_.size() == q.size() && cached_q_ == q && kkt_.regularization() == Regularization::Release;
  if (!cached || baumgarte_.enabled) evaluate_constraints(model_, q, ws_.constraints, ws_.phi, &ws_.J);
  if (!cached) {
    kkt_.factorize(ws_.J, Regularization::Release);
    cached_q_ = q;
  }
  generalized_forces(model_, effects_, t, q, v, z, Q_);
  evaluate_gamma(model_, q, v, ws_.constraints, gamma_);
  if (baumgarte_.enabled) {
    // Φ̈ + 2α Φ̇ + β² Φ = 0 (Baumgarte 1972).
    evaluate_velocity_rhs(model_, ws_.constraints, nu_);
    gamma_ -= 2.0 * baumgarte_.alpha * (ws_.J * v - nu_) + baumgarte_.beta * baumgarte_.beta * ws_.phi;
  }
  kkt_.solve(Q_, gamma_, vdot, lambda);
}

void Dynamics::derivative(double t, const VecX& y, VecX& ydot) {
  const int nq = model_.nq(), nv = model_.ngc(), nz = effects_.aux_size();
  q_ = y.head(nq);
  v_ = y.segment(nq, nv);
  z_ = y.tail(nz);
  ydot.resize(nq + nv + nz);
  for (int b = 0; b < model_.nb(); ++b) {
    ydot.segment<3>(7 * b) = v_.segment<3>(6 * b);
    const Quat p(q_(7 * b + 3), q_(7 * b + 4), q_(7 * b + 5), q_(7 * b + 6));
    const Vec3 w = v_.segment<3>(6 * b + 3);
    // ṗ = ½ p ⊗ (0, ω')
    const Quat pd = p * Quat(0.0, w.x(), w.y(), w.z());
    ydot.segment<4>(7 * b + 3) << 0.5 * pd.w(), 0.5 * pd.x(), 0.5 * pd.y(), 0.5 * pd.z();
  }
  accelerations(t, q_, v_, z_, vdot_, lambda_);
  ydot.segment(nq, nv) = vdot_;
  if (nz > 0) {
    aux_derivative(effects_, q_, v_, z_, zdot_);
    ydot.tail(nz) = zdot_;
  }
}

}  // namespace loopsim
