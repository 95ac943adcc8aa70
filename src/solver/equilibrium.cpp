#include "solver/equilibrium.hpp"

#include <Eigen/LU>
#include <cmath>

#include "common/numerics.hpp"
#include "dynamics/constraints.hpp"
#include "dynamics/force_element.hpp"
#include "model/state.hpp"

namespace loopsim {

Effects static_effects(const Effects& effects) {
  Effects e = effects;
  for (const ForceElement* el : force_elements_in_order()) el->make_static(e);
  return e;
}

namespace {

struct System {
  const Model& model;
  const Effects& effects;
  const std::vector<HeldScalar>& held;
  const EquilibriumOptions& options;
  ConstraintWorkspace ws;
  RowSparse J;
  std::vector<int> rows;  // active Φ rows
  VecX v0, z0, Q, phi;

  System(const Model& m, const Effects& e, const std::vector<HeldScalar>& h, const EquilibriumOptions& o)
      : model(m), effects(e), held(h), options(o), ws(m), J(make_constraint_jacobian(m)) {
    if (!o.drivers.empty()) ws.drivers = o.drivers;
    for (int r = 0; r < m.ncn(); ++r)
      if (o.active_rows.empty() || o.active_rows[r]) rows.push_back(r);
    v0 = VecX::Zero(m.ngc());
    z0 = VecX::Zero(e.aux_size());
  }

  int n() const { return model.ngc(); }
  int m() const { return static_cast<int>(rows.size()); }
  int h() const { return static_cast<int>(held.size()); }

  // g = Q − Φ_qᵀλ − H_qᵀμ at q (the force balance), with Φ and H into c when given.
  VecX force_balance(const VecX& q, const VecX& lambda, const VecX& mu, VecX* c = nullptr, MatX* A = nullptr) {
    evaluate_constraints(model, q, ws, phi, &J);
    generalized_forces(model, effects, 0.0, q, v0, z0, Q);
    if (options.applied) options.applied(q, Q);
    // Φ_q's rows read where they are stored (row-major sparse): the same products, in the same
    // order, as with the rows made dense, without densifying Φ_q at each of the stiffness's 2n
    // evaluations.
    VecX g = Q;
    for (int k = 0; k < m(); ++k)
      for (RowSparse::InnerIterator it(J, rows[k]); it; ++it) g(it.col()) -= lambda(k) * it.value();
    if (c) c->resize(m() + h());
    if (A) A->setZero(m() + h(), n());
    for (int k = 0; k < m(); ++k) {
      if (c) (*c)(k) = phi(rows[k]);
      if (A)
        for (RowSparse::InnerIterator it(J, rows[k]); it; ++it) (*A)(k, it.col()) = it.value();
    }
    for (int k = 0; k < h(); ++k) {
      Eigen::Matrix<double, 1, Eigen::Dynamic> grad(n());
      const double value = held[k].value(q, &grad);
      g -= mu(k) * grad.transpose();
      if (c) (*c)(m() + k) = value - held[k].target;
      if (A) A->row(m() + k) = grad;
    }
    return g;
  }
};

}  // namespace

// Partial pivoting (blocked: 0.45 against 2.6 ms for full pivoting at the J-turn's 206 unknowns)
// when its solution's backward error is what a stable elimination leaves — within γ_N ρ (‖K‖ ‖d‖ +
// ‖rhs‖), ρ = 10³ a growth factor partial pivoting rarely reaches (Higham, Accuracy and Stability,
// §9.4) — and full pivoting otherwise.
VecX solve_dense_checked(const MatX& K, const VecX& rhs) {
  const VecX d = K.partialPivLu().solve(rhs);
  if (d.allFinite()) {
    const double bound = 1e3 * numerics::gamma(static_cast<int>(K.rows())) *
                         (K.cwiseAbs().rowwise().sum().maxCoeff() * d.cwiseAbs().maxCoeff() + rhs.cwiseAbs().maxCoeff());
    if ((K * d - rhs).cwiseAbs().maxCoeff() <= bound) return d;
  }
  return K.fullPivLu().solve(rhs);
}

EquilibriumResult solve_equilibrium(const Model& model, const Effects& effects, VecX& q, const std::vector<HeldScalar>& held,
                                    const EquilibriumOptions& options) {
  EquilibriumResult res;
  System sys(model, effects, held, options);
  const int n = sys.n(), mc = sys.m() + sys.h();
  VecX lambda = VecX::Zero(sys.m()), mu = VecX::Zero(sys.h());
  VecX c;
  MatX A;
  // Multipliers first: the least-squares λ, μ for the current q (Φ_qᵀλ + H_qᵀμ ≈ Q).
  VecX g = sys.force_balance(q, lambda, mu, &c, &A);
  {
    const VecX lm = A.transpose().colPivHouseholderQr().solve(g);
    lambda = lm.head(sys.m());
    mu = lm.tail(sys.h());
  }
  auto merit = [&](const VecX& gg, const VecX& cc) {
    return std::max(gg.cwiseAbs().maxCoeff(), cc.size() ? cc.cwiseAbs().maxCoeff() * 1e6 : 0.0);
  };
  for (res.iterations = 0;; ++res.iterations) {
    g = sys.force_balance(q, lambda, mu, &c, &A);
    Eigen::Index worst = 0;
    res.force_residual = g.cwiseAbs().maxCoeff(&worst);
    res.worst_coordinate = static_cast<int>(worst);
    res.constraint_residual = c.size() ? c.cwiseAbs().maxCoeff() : 0.0;
    if (!std::isfinite(res.force_residual)) return res;
    res.held_multipliers = mu;
    if (res.force_residual <= options.force_tolerance && res.constraint_residual <= options.constraint_tolerance) {
      res.converged = true;
      return res;
    }
    if (res.iterations >= options.max_iterations) return res;
    // G = ∂g/∂q by central differences in the increments (h = √ε·scale for a second-order rule: ε^(1/3)).
    MatX G(n, n);
    const double step = 1e-6;
    for (int i = 0; i < n; ++i) {
      VecX dq = VecX::Zero(n);
      dq(i) = step;
      VecX qp = q, qm = q;
      apply_increment(qp, dq);
      apply_increment(qm, -dq);
      G.col(i) = (sys.force_balance(qp, lambda, mu) - sys.force_balance(qm, lambda, mu)) / (2.0 * step);
    }
    MatX K = MatX::Zero(n + mc, n + mc);
    K.topLeftCorner(n, n) = G;
    K.topRightCorner(n, mc) = -A.transpose();
    K.bottomLeftCorner(mc, n) = A;
    VecX rhs(n + mc);
    rhs << -g, -c;
    const VecX d = solve_dense_checked(K, rhs);
    if (!d.allFinite()) return res;
    // Backtracking on the merit max(|g|, 1e6·|c|) (forces in N against violations in m).
    const double f0 = merit(g, c);
    double alpha = 1.0;
    VecX q_try, lambda_try, mu_try, c_try;
    for (int k = 0; k < 12; ++k, alpha *= 0.5) {
      q_try = q;
      apply_increment(q_try, alpha * d.head(n));
      lambda_try = lambda + alpha * d.segment(n, sys.m());
      mu_try = mu + alpha * d.tail(sys.h());
      const VecX g_try = sys.force_balance(q_try, lambda_try, mu_try, &c_try);
      if (merit(g_try, c_try) < f0 || k == 11) break;
    }
    q = q_try;
    lambda = lambda_try;
    mu = mu_try;
  }
}

}  // namespace loopsim
