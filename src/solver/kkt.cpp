#include "solver/kkt.hpp"

#include <algorithm>

namespace loopsim {

KktSolver::KktSolver(const Model& model, LinearSolverKind kind)
    : model_(model), kind_(kind), n_(model.ngc()), m_(model.ncn()) {
  for (const Body& b : model.bodies) {
    Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
    M.topLeftCorner<3, 3>() = b.mass * Mat3::Identity();
    M.bottomRightCorner<3, 3>() = b.inertia;
    M_.push_back(M);
    // A singular J' (planar idealization) has no inverse: regularize its inverse the same way
    // the augmented matrix regularizes M (ρ relative to the largest entry).
    Eigen::Matrix<double, 6, 6> Mr = M;
    Mr.diagonal().array() += 1e-12 * M.diagonal().maxCoeff();
    Minv_.push_back(Mr.inverse());
  }
  rho_ = 0.0;
  for (const auto& M : M_) rho_ = std::max(rho_, 1e-12 * M.diagonal().maxCoeff());

  std::vector<Eigen::Triplet<double>> t;
  if (kind_ == LinearSolverKind::Augmented) {
    for (int b = 0; b < model.nb(); ++b)
      for (int c = 0; c < 6; ++c)
        for (int r = c; r < 6; ++r)
          if (r == c || (r >= 3 && c >= 3)) t.emplace_back(6 * b + r, 6 * b + c, 0.0);
    for (int r = 0; r < m_; ++r) {
      for (int k = model.row_ptr[r]; k < model.row_ptr[r + 1]; ++k)
        for (int c = 0; c < 6; ++c) t.emplace_back(n_ + r, 6 * model.row_bodies[k] + c, 0.0);
      t.emplace_back(n_ + r, n_ + r, 0.0);
    }
    K_.resize(n_ + m_, n_ + m_);
  } else {
    // S(r, s) is structurally nonzero when rows r and s share a body.
    std::vector<std::vector<std::pair<int, int>>> rows_of_body(model.nb());  // (row, slot)
    for (int r = 0; r < m_; ++r)
      for (int k = model.row_ptr[r]; k < model.row_ptr[r + 1]; ++k)
        rows_of_body[model.row_bodies[k]].emplace_back(r, k - model.row_ptr[r]);
    for (int b = 0; b < model.nb(); ++b)
      for (const auto& [ra, sa] : rows_of_body[b])
        for (const auto& [rb, sb] : rows_of_body[b])
          if (ra >= rb) {
            t.emplace_back(ra, rb, 0.0);
            schur_pairs_.push_back({b, ra, sa, rb, sb, -1});
          }
    for (int r = 0; r < m_; ++r) t.emplace_back(r, r, 0.0);
    K_.resize(m_, m_);
  }
  K_.setFromTriplets(t.begin(), t.end());  // duplicates summed: the pattern is the union
  K_.makeCompressed();
  auto index = [&](int r, int c) { return static_cast<int>(&K_.coeffRef(r, c) - K_.valuePtr()); };
  if (kind_ == LinearSolverKind::Augmented) {
    for (int r = 0; r < m_; ++r)
      for (int k = model.row_ptr[r]; k < model.row_ptr[r + 1]; ++k)
        for (int c = 0; c < 6; ++c) j_to_k_.push_back(index(n_ + r, 6 * model.row_bodies[k] + c));
    for (int r = 0; r < m_; ++r) dual_diag_.push_back(index(n_ + r, n_ + r));
    // M blocks are constant: write them once.
    for (int b = 0; b < model.nb(); ++b)
      for (int c = 0; c < 6; ++c)
        for (int r = c; r < 6; ++r)
          if (r == c || (r >= 3 && c >= 3)) {
            const int k = index(6 * b + r, 6 * b + c);
            K_.valuePtr()[k] = M_[b](r, c) + (r == c ? rho_ : 0.0);
          }
  } else {
    for (auto& p : schur_pairs_) p.k = index(p.row_a, p.row_b);
    for (int r = 0; r < m_; ++r) dual_diag_.push_back(index(r, r));
  }
  for (int r = 0; r < m_; ++r)
    for (int k = model.row_ptr[r]; k < model.row_ptr[r + 1]; ++k)
      for (int c = 0; c < 6; ++c) k_row_.push_back(r);
  active_.assign(m_, 1);
  ldlt_.analyzePattern(K_);
  rhs_.resize(K_.rows());
  sol_.resize(K_.rows());
}

void KktSolver::set_active_rows(const std::vector<char>& active) { active_ = active; }

bool KktSolver::factorize(const RowSparse& J) {
  J_ = &J;
  ++factorizations_;
  const double* jv = J.valuePtr();
  // δ relative to the largest diagonal of Φ_q M⁻¹ Φ_qᵀ (a cheap bound: Σ_k J_rk² / M_kk).
  double s = 0.0;
  for (int r = 0; r < m_; ++r) {
    double d = 0.0;
    for (int k = model_.row_ptr[r]; k < model_.row_ptr[r + 1]; ++k) {
      const int b = model_.row_bodies[k];
      const double* g = jv + J.outerIndexPtr()[r] + 6 * (k - model_.row_ptr[r]);
      for (int c = 0; c < 6; ++c) d += g[c] * g[c] * Minv_[b](c, c);
    }
    s = std::max(s, d);
  }
  delta_ = 1e-10 * std::max(s, 1e-300);
  double* kv = K_.valuePtr();
  if (kind_ == LinearSolverKind::Augmented) {
    for (size_t k = 0; k < j_to_k_.size(); ++k) kv[j_to_k_[k]] = active_[k_row_[k]] ? jv[k] : 0.0;
    for (int r = 0; r < m_; ++r) kv[dual_diag_[r]] = active_[r] ? -delta_ : -1.0;
  } else {
    for (const auto& p : schur_pairs_) kv[p.k] = 0.0;
    for (int idx : dual_diag_) kv[idx] = 0.0;
    for (const auto& p : schur_pairs_) {
      if (!active_[p.row_a] || !active_[p.row_b]) continue;
      const Eigen::Map<const Eigen::Matrix<double, 1, 6>> ga(jv + J.outerIndexPtr()[p.row_a] + 6 * p.slot_a);
      const Eigen::Map<const Eigen::Matrix<double, 1, 6>> gb(jv + J.outerIndexPtr()[p.row_b] + 6 * p.slot_b);
      kv[p.k] += ga * Minv_[p.body] * gb.transpose();
    }
    for (int r = 0; r < m_; ++r) kv[dual_diag_[r]] += active_[r] ? delta_ : 1.0;
  }
  ldlt_.factorize(K_);
  return ldlt_.info() == Eigen::Success;
}

void KktSolver::multiply_unregularized(const VecX& x, const VecX& y, VecX& top, VecX& bottom) const {
  top.resize(n_);
  for (int b = 0; b < model_.nb(); ++b) top.segment<6>(6 * b) = M_[b] * x.segment<6>(6 * b);
  top.noalias() += J_->transpose() * y;  // y is zero on switched-off rows
  bottom.noalias() = *J_ * x;
  for (int r = 0; r < m_; ++r)
    if (!active_[r]) bottom(r) = 0.0;
}

void KktSolver::solve_regularized(const VecX& a, const VecX& b, VecX& x, VecX& y) {
  if (kind_ == LinearSolverKind::Augmented) {
    rhs_.head(n_) = a;
    rhs_.tail(m_) = b;
    sol_ = ldlt_.solve(rhs_);
    x = sol_.head(n_);
    y = sol_.tail(m_);
    return;
  }
  // Schur: S y = Φ_q M⁻¹ a − b, x = M⁻¹ (a − Φ_qᵀ y).
  VecX Ma(n_);
  for (int k = 0; k < model_.nb(); ++k) Ma.segment<6>(6 * k) = Minv_[k] * a.segment<6>(6 * k);
  rhs_ = *J_ * Ma - b;
  for (int r = 0; r < m_; ++r)
    if (!active_[r]) rhs_(r) = 0.0;
  y = ldlt_.solve(rhs_);
  const VecX r = a - J_->transpose() * y;
  x.resize(n_);
  for (int k = 0; k < model_.nb(); ++k) x.segment<6>(6 * k) = Minv_[k] * r.segment<6>(6 * k);
}

void KktSolver::solve(const VecX& a, const VecX& b, VecX& x, VecX& y) {
  if (m_ == 0) {
    x.resize(n_);
    for (int k = 0; k < model_.nb(); ++k) x.segment<6>(6 * k) = Minv_[k] * a.segment<6>(6 * k);
    y.resize(0);
    return;
  }
  b_masked_ = b;
  for (int r = 0; r < m_; ++r)
    if (!active_[r]) b_masked_(r) = 0.0;
  solve_regularized(a, b_masked_, x, y);
  // One step of iterative refinement against the unregularized system.
  VecX top, bottom, dx, dy;
  multiply_unregularized(x, y, top, bottom);
  solve_regularized(a - top, b_masked_ - bottom, dx, dy);
  x += dx;
  y += dy;
}

}  // namespace loopsim
