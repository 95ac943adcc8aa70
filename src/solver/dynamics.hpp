// The state derivative of the index-1 form: q̇ from v, and v̇ with the multipliers from Eq. 23,
// plus the effects' auxiliary states z (a controller's integral) with ż from the effects,
//
//   [ M   Φ_qᵀ ] [ v̇ ]   [ Q(t, q, v) ]
//   [ Φ_q  0   ] [ λ ] = [ γ(q, v)    ]          (Baumgarte: γ − 2α Φ̇ − β² Φ)
//
// solved with Regularization::Release (kkt.hpp, numerics.hpp): at a singular pose the multipliers of
// the rows that become dependent are bounded instead of growing like 1/σ. Those directions act on
// the bodies only through M⁻¹Φ_qᵀ, which is M-orthogonal to the manifold's tangent space, so
// releasing them changes the motion normal to the manifold, which the projections remove; enforcing
// them makes the right-hand side near the pass a ratio of vanishing quantities whose error grows
// like 1/σ, and the adaptive integrators' steps shrink geometrically towards the pass until they
// underflow (measured on the IFToMM four-bar with dopri5 at tolerance 10⁻¹⁰).
//
// and ṙ = v_r, ṗ = ½ p ⊗ (0, ω') for the quaternions (integrated as plain components and
// normalized after every step, so the integrators keep their order).
#pragma once

#include <limits>
#include "dynamics/effects.hpp"
#include "solver/kkt.hpp"
#include "solver/projection.hpp"

namespace loopsim {

struct BaumgarteGains {
  bool enabled = false;
  double alpha = 10.0, beta = 10.0;  // 1/s
};

class Dynamics {
 public:
  Dynamics(const Model& model, const Effects& effects, LinearSolverKind linear, BaumgarteGains baumgarte = {});

  // v̇ and λ at (t, q, v) (Eq. 23), z the effects' auxiliary states. Factorizes Φ_q(q) unless q
  // equals the last factorized q.
  void accelerations(double t, const VecX& q, const VecX& v, const VecX& z, VecX& vdot, VecX& lambda);
  // y = (q, v, z) stacked: ẏ = (q̇, v̇, ż).
  void derivative(double t, const VecX& y, VecX& ydot);
  // Tells the cache that kkt() holds Φ_q(q) factorized (after a velocity projection at q).
  void factorized_at(const VecX& q) { cached_q_ = q; }
  // Whether kkt() holds Φ_q(q) factorized for Eq. 23 (Release), as after an evaluation at q.
  bool holds_factorization_at(const VecX& q) const {
    return cached_q_.size() == q.size() && cached_q_ == q && kkt_.regularization() == Regularization::Release;
  }

  KktSolver& kkt() { return kkt_; }
  ProjectionWorkspace& workspace() { return ws_; }
  const Model& model() const { return model_; }
  const Effects& effects() const { return effects_; }
  long evaluations() const { return evaluations_; }
  // A step that ends on an input corner at t_end: its stages at t_end take the drivers' motion
  // leading up to the corner (its left limit), those of the next step the motion after it.
  // +∞ (the default): no corner ahead.
  void set_step_end_corner(double t_end) { corner_ = t_end; }

 private:
  const Model& model_;
  const Effects& effects_;
  KktSolver kkt_;
  ProjectionWorkspace ws_;
  BaumgarteGains baumgarte_;
  VecX cached_q_, Q_, gamma_, nu_, q_, v_, z_, vdot_, lambda_, zdot_;
  long evaluations_ = 0;
  double corner_ = std::numeric_limits<double>::infinity();
};

}  // namespace loopsim
