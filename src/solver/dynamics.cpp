#include "solver/dynamics.hpp"

namespace loopsim {

Dynamics::Dynamics(const Model& model, const Effects& effects, LinearSolverKind linear, BaumgarteGains baumgarte)
    : model_(model), effects_(effects), kkt_(model, linear), ws_(model), baumgarte_(baumgarte) {}

void Dynamics::accelerations(double t, const VecX& q, const VecX& v, VecX& vdot, VecX& lambda) {
  ++evaluations_;
  const bool cached = cached_q_.size() == q.size() && cached_q_ == q;
  if (!cached || baumgarte_.enabled) evaluate_constraints(model_, q, ws_.constraints, ws_.phi, &ws_.J);
  if (!cached) {
    kkt_.factorize(ws_.J);
    cached_q_ = q;
  }
  generalized_forces(model_, effects_, t, q, v, Q_);
  evaluate_gamma(model_, q, v, ws_.constraints, gamma_);
  if (baumgarte_.enabled) {
    // Φ̈ + 2α Φ̇ + β² Φ = 0 (Baumgarte 1972).
    gamma_ -= 2.0 * baumgarte_.alpha * (ws_.J * v) + baumgarte_.beta * baumgarte_.beta * ws_.phi;
  }
  kkt_.solve(Q_, gamma_, vdot, lambda);
}

void Dynamics::derivative(double t, const VecX& y, VecX& ydot) {
  const int nq = model_.nq(), nv = model_.ngc();
  q_ = y.head(nq);
  v_ = y.tail(nv);
  ydot.resize(nq + nv);
  for (int b = 0; b < model_.nb(); ++b) {
    ydot.segment<3>(7 * b) = v_.segment<3>(6 * b);
    const Quat p(q_(7 * b + 3), q_(7 * b + 4), q_(7 * b + 5), q_(7 * b + 6));
    const Vec3 w = v_.segment<3>(6 * b + 3);
    // ṗ = ½ p ⊗ (0, ω')
    const Quat pd = p * Quat(0.0, w.x(), w.y(), w.z());
    ydot.segment<4>(7 * b + 3) << 0.5 * pd.w(), 0.5 * pd.x(), 0.5 * pd.y(), 0.5 * pd.z();
  }
  accelerations(t, q_, v_, vdot_, lambda_);
  ydot.tail(nv) = vdot_;
}

}  // namespace loopsim
