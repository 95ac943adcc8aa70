#include "solver/kkt.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <set>
#include <limits>

#include "solver/assembly.hpp"
#include "common/numerics.hpp"

namespace loopsim {

std::vector<int> kkt_elimination_order(const Model& model) {
  const int nb = model.nb(), m = model.ncn(), n = 6 * nb;
  // Rows grouped by owner (joint, or coupling), and the bodies each owner touches.
  std::map<int, std::vector<int>> rows_of_owner;
  for (int r = 0; r < m; ++r) rows_of_owner[model.row_owner_joint[r]].push_back(r);
  std::map<int, std::set<int>> bodies_of_owner;
  std::vector<std::set<int>> owners_of(nb), adj(nb);
  for (const auto& [owner, rows] : rows_of_owner)
    for (int r : rows)
      for (int a = model.row_ptr[r]; a < model.row_ptr[r + 1]; ++a) {
        bodies_of_owner[owner].insert(model.row_bodies[a]);
        owners_of[model.row_bodies[a]].insert(owner);
      }
  for (const auto& [owner, bodies] : bodies_of_owner)
    for (int a : bodies)
      for (int b : bodies)
        if (a != b) adj[a].insert(b);
  std::vector<int> perm(n + m, -1);
  std::vector<char> done(nb, 0);
  std::set<int> placed;
  int next = 0;
  auto place = [&](int owner) {
    for (int r : rows_of_owner[owner]) perm[n + r] = next++;
    placed.insert(owner);
  };
  for (int step = 0; step < nb; ++step) {
    // Greedy minimum degree on the body graph (ties: lowest index: deterministic).
    int b = -1;
    for (int k = 0; k < nb; ++k)
      if (!done[k] && (b < 0 || adj[k].size() < adj[b].size())) b = k;
    done[b] = 1;
    for (int c = 0; c < 6; ++c) perm[6 * b + c] = next++;
    // Rows whose bodies are now all eliminated: their pivots come from the bodies' Schur complement.
    std::vector<int> open;
    size_t after = 0;  // rows placed right after this body
    for (int owner : owners_of[b]) {
      if (placed.count(owner)) continue;
      bool all = true;
      for (int k : bodies_of_owner[owner]) all = all && done[k];
      if (all) {
        place(owner);
        after += rows_of_owner[owner].size();
      } else {
        open.push_back(owner);
      }
    }
    // The body carries one joint towards bodies not yet eliminated (as a tree body carries the
    // joint to its parent), if the rows placed after it stay within its six coordinates: then they
    // are generically independent on this body alone, and their pivots are −(J_b M_b⁻¹ J_bᵀ) < 0
    // however small δ is. A second joint on the same body would make some of its rows dependent
    // on the first's there (a crank's ground pin and its coupler pin both hold the crank's two
    // out-of-plane rotations): their pivots would be −δ, tiny for the geometric δ of Release,
    // and the factorization's growth 1/δ (measured: zero pivots on the 81-bar chain). Such a joint
    // waits until its other bodies are eliminated. Prefer the joint with the most rows.
    int carry = -1;
    for (int owner : open)
      if (after + rows_of_owner[owner].size() <= 6 &&
          (carry < 0 || rows_of_owner[owner].size() > rows_of_owner[carry].size()))
        carry = owner;
    if (carry >= 0) place(carry);
    // Eliminating the body joins its neighbours (the fill).
    for (int a : adj[b]) {
      adj[a].erase(b);
      for (int c : adj[b])
        if (a != c) adj[a].insert(c);
    }
    adj[b].clear();
  }
  for (int r = 0; r < m; ++r)
    if (perm[n + r] < 0) perm[n + r] = next++;
  return perm;
}

std::vector<int> kkt_block_starts(const Model& model, const std::vector<int>& perm) {
  const int n = model.ngc(), m = model.ncn();
  // Of each factored position: its body (≥ 0), or its row's owner (< 0: −2 − (owner + m)).
  std::vector<int> owner_at(n + m, 0);
  for (int i = 0; i < n; ++i) owner_at[perm[i]] = i / 6;
  for (int r = 0; r < m; ++r) owner_at[perm[n + r]] = -2 - (model.row_owner_joint[r] + m);
  std::vector<int> starts{0};
  for (int i = 1; i < n + m; ++i)
    if (owner_at[i] != owner_at[i - 1]) starts.push_back(i);
  if (n + m > 0) starts.push_back(n + m);
  return starts;
}

KktSolver::KktSolver(const Model& model, LinearSolverKind kind)
    : model_(model),
      kind_(kind),
      n_(model.ngc()),
      m_(model.ncn()),
      augmented_(kind != LinearSolverKind::Schur),
      block_(kind == LinearSolverKind::Augmented) {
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
  double heaviest = 0.0;
  for (const auto& M : M_) {
    rho_ = std::max(rho_, 1e-12 * M.diagonal().maxCoeff());
    heaviest = std::max(heaviest, M(0, 0));
  }
  // The geometric metric W = m_max·diag(I₃, L² I₃) per body (header).
  const double L = characteristic_length(model);
  w_translation_ = 1.0 / std::max(heaviest, 1e-300);
  w_rotation_ = w_translation_ / (L * L);
  for (const auto& Minv : Minv_) {
    std::array<double, 6> exact, release;
    for (int c = 0; c < 6; ++c) {
      exact[c] = Minv(c, c);
      release[c] = std::min(Minv(c, c), c < 3 ? w_translation_ : w_rotation_);
    }
    exact_weight_.push_back(exact);
    release_weight_.push_back(release);
  }

  std::vector<Eigen::Triplet<double>> t;
  if (augmented_) perm_ = kkt_elimination_order(model);
  // Entry (i, j) of the augmented matrix, stored in the upper triangle of the permuted matrix:
  // with the natural ordering, SimplicialLDLT factorizes a column-major upper triangle in place
  // (a lower one it would first copy into upper form, 5 % of the J-turn's time).
  auto at = [&](int i, int j) {
    const int a = perm_[i], b = perm_[j];
    return std::pair<int, int>{std::min(a, b), std::max(a, b)};
  };
  if (augmented_) {
    auto add = [&](int i, int j) {
      const auto [r, c] = at(i, j);
      t.emplace_back(r, c, 0.0);
    };
    for (int b = 0; b < model.nb(); ++b)
      for (int c = 0; c < 6; ++c)
        for (int r = c; r < 6; ++r)
          if (r == c || (r >= 3 && c >= 3)) add(6 * b + r, 6 * b + c);
    for (int r = 0; r < m_; ++r) {
      for (int k = model.row_ptr[r]; k < model.row_ptr[r + 1]; ++k)
        for (int c = 0; c < 6; ++c) add(n_ + r, 6 * model.row_bodies[k] + c);
      add(n_ + r, n_ + r);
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
  if (block_) {
    // The block LDLᵀ (kkt_block_starts); its pattern is the lower triangle: (c, r).
    std::vector<std::pair<int, int>> lower;
    lower.reserve(t.size());
    for (const auto& e : t) lower.emplace_back(e.col(), e.row());
    block_ldlt_.analyze(kkt_block_starts(model, perm_), lower);
    kv_ = block_ldlt_.values();
  } else {
    K_.setFromTriplets(t.begin(), t.end());  // duplicates summed: the pattern is the union
    K_.makeCompressed();
    kv_ = K_.valuePtr();
  }
  auto index = [&](int i, int j) {
    const auto [r, c] = augmented_ ? at(i, j) : std::pair<int, int>{i, j};
    if (block_) return block_ldlt_.index(c, r);
    return static_cast<int>(&K_.coeffRef(r, c) - K_.valuePtr());
  };
  if (augmented_) {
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
            kv_[k] = M_[b](r, c) + (r == c ? rho_ : 0.0);
          }
  } else {
    for (auto& p : schur_pairs_) p.k = index(p.row_a, p.row_b);
    for (int r = 0; r < m_; ++r) dual_diag_.push_back(index(r, r));
  }
  for (int r = 0; r < m_; ++r)
    for (int k = model.row_ptr[r]; k < model.row_ptr[r + 1]; ++k)
      for (int c = 0; c < 6; ++c) k_row_.push_back(r);
  active_.assign(m_, 1);
  delta_.assign(m_, 0.0);
  // Terms of each residual entry: a row sums 6 products per body it touches, plus b; a body
  // coordinate sums its row of M (6) and its column of Φ_q (one product per row touching the body),
  // plus a.
  std::vector<int> rows_on_body(model.nb(), 0);
  for (int r = 0; r < m_; ++r) {
    const int terms = 6 * (model.row_ptr[r + 1] - model.row_ptr[r]);
    row_exact_threshold_.push_back(numerics::gamma(terms));
    row_residual_gamma_.push_back(numerics::gamma(terms + 1));
    for (int k = model.row_ptr[r]; k < model.row_ptr[r + 1]; ++k) ++rows_on_body[model.row_bodies[k]];
  }
  for (int b = 0; b < model.nb(); ++b) body_residual_gamma_.push_back(numerics::gamma(6 + rows_on_body[b] + 1));
  if (block_)
    ;  // analyzed above
  else if (augmented_)
    ldlt_kkt_.analyzePattern(K_);
  else
    ldlt_schur_.analyzePattern(K_);
  rhs_.resize(augmented_ ? n_ + m_ : m_);
  sol_.resize(augmented_ ? n_ + m_ : m_);
}

void KktSolver::set_active_rows(const std::vector<char>& active) { active_ = active; }

bool KktSolver::factorize(const RowSparse& J, Regularization regularization) {
  J_ = &J;
  regularization_ = regularization;
  ++factorizations_;
  const double* jv = J.valuePtr();
  // Release: δ_r = √u · Σ_k J_rk² min((M⁻¹)_kk, W⁻¹_kk), the row's own diagonal in the geometric
  // metric (header); Exact: δ_r = γ_n · Σ_k J_rk² (M⁻¹)_kk, the rounding level of the row's own
  // diagonal of Φ_q M⁻¹ Φ_qᵀ (header).
  const bool release = regularization == Regularization::Release;
  double largest = 0.0;
  const std::vector<std::array<double, 6>>& weight = release ? release_weight_ : exact_weight_;
  for (int r = 0; r < m_; ++r) {
    double d = 0.0;
    for (int k = model_.row_ptr[r]; k < model_.row_ptr[r + 1]; ++k) {
      const double* w = weight[model_.row_bodies[k]].data();
      const double* g = jv + J.outerIndexPtr()[r] + 6 * (k - model_.row_ptr[r]);
      for (int c = 0; c < 6; ++c) d += g[c] * g[c] * w[c];
    }
    delta_[r] = d;
    largest = std::max(largest, d);
  }
  // A row that is zero at this pose (an axis row of a joint whose axes happen to coincide) still
  // needs a positive pivot: it takes the smallest positive scale, u relative to the largest row.
  const double tiny = std::max(largest, 1e-300) * numerics::kUnitRoundoff;
  for (int r = 0; r < m_; ++r)
    delta_[r] = (release ? numerics::kReleaseThreshold : row_exact_threshold_[r]) * std::max(delta_[r], tiny);
  double* kv = kv_;
  if (augmented_) {
    for (size_t k = 0; k < j_to_k_.size(); ++k) kv[j_to_k_[k]] = active_[k_row_[k]] ? jv[k] : 0.0;
    for (int r = 0; r < m_; ++r) kv[dual_diag_[r]] = active_[r] ? -delta_[r] : -1.0;
  } else {
    for (const auto& p : schur_pairs_) kv[p.k] = 0.0;
    for (int idx : dual_diag_) kv[idx] = 0.0;
    for (const auto& p : schur_pairs_) {
      if (!active_[p.row_a] || !active_[p.row_b]) continue;
      const Eigen::Map<const Eigen::Matrix<double, 1, 6>> ga(jv + J.outerIndexPtr()[p.row_a] + 6 * p.slot_a);
      const Eigen::Map<const Eigen::Matrix<double, 1, 6>> gb(jv + J.outerIndexPtr()[p.row_b] + 6 * p.slot_b);
      kv[p.k] += ga * Minv_[p.body] * gb.transpose();
    }
    for (int r = 0; r < m_; ++r) kv[dual_diag_[r]] += active_[r] ? delta_[r] : 1.0;
  }
  if (block_) return block_ldlt_.factorize();
  if (augmented_) {
    ldlt_kkt_.factorize(K_);
    return ldlt_kkt_.info() == Eigen::Success;
  }
  ldlt_schur_.factorize(K_);
  return ldlt_schur_.info() == Eigen::Success;
}

MatX KktSolver::regularized_matrix() const {
  if (!augmented_) return MatX();
  const int N = n_ + m_;
  MatX A = MatX::Zero(N, N);
  std::vector<int> inv(N);
  for (int i = 0; i < N; ++i) inv[perm_[i]] = i;
  if (block_) {
    for (int j = 0; j < N; ++j)
      for (int i = j; i < N; ++i) {
        const int k = block_ldlt_.index(i, j);
        if (k >= 0) A(inv[i], inv[j]) = A(inv[j], inv[i]) = block_ldlt_.values()[k];
      }
  } else {
    for (int c = 0; c < K_.outerSize(); ++c)
      for (ColSparse::InnerIterator it(K_, c); it; ++it) A(inv[it.row()], inv[c]) = A(inv[c], inv[it.row()]) = it.value();
  }
  return A;
}

VecX KktSolver::pivots() const {
  if (!augmented_) return VecX();
  const VecX& D = block_ ? block_ldlt_.vectorD() : ldlt_kkt_.vectorD();
  VecX out(n_ + m_);
  for (int i = 0; i < n_ + m_; ++i) out(i) = D(perm_[i]);
  return out;
}

int KktSolver::weakest_row(double* ratio) const {
  int worst = -1;
  double best = std::numeric_limits<double>::infinity();
  const VecX& D = block_ ? block_ldlt_.vectorD() : augmented_ ? ldlt_kkt_.vectorD() : ldlt_schur_.vectorD();
  for (int r = 0; r < m_; ++r) {
    if (!active_[r]) continue;
    const int at = augmented_ ? perm_[n_ + r] : ldlt_schur_.permutationP().indices()(r);
    const double theta = regularization_ == Regularization::Release ? numerics::kReleaseThreshold : row_exact_threshold_[r];
    const double relative = std::abs(D(at)) * theta / delta_[r];
    if (relative < best) {
      best = relative;
      worst = r;
    }
  }
  if (ratio) *ratio = worst >= 0 ? best : -1.0;
  return worst;
}

void KktSolver::residual(const VecX& a, const VecX& b, const VecX& x, const VecX& y, VecX& top, VecX& bottom,
                         VecX* bound_top, VecX* bound_bottom) const {
  // top = a − (M x + Φ_qᵀ y), bottom = b − Φ_q x, and (when asked) their rounding bounds γ_k (|a| +
  // |M||x| + |Φ_q|ᵀ|y|), γ_k (|b| + |Φ_q||x|), k the terms of the longest row or column sum
  // (numerics.hpp).
  const bool bounds = bound_top != nullptr;
  bottom.resize(m_);
  if (bounds) {
    bound_top->resize(n_);
    bound_bottom->resize(m_);
  }
  multiply_mass(model_, x, top);
  if (bounds)
    for (int b_ = 0; b_ < model_.nb(); ++b_) {
      const Body& body = model_.bodies[b_];
      bound_top->segment<3>(6 * b_) = body.mass * x.segment<3>(6 * b_).cwiseAbs();
      bound_top->segment<3>(6 * b_ + 3) = body.inertia.cwiseAbs() * x.segment<3>(6 * b_ + 3).cwiseAbs();
    }
  const double* jv = J_->valuePtr();
  const int* outer = J_->outerIndexPtr();
  for (int r = 0; r < m_; ++r) {
    if (!active_[r]) {
      bottom(r) = 0.0;
      if (bounds) (*bound_bottom)(r) = 0.0;
      continue;
    }
    double s = 0.0, sa = 0.0;
    const double yr = y(r);
    for (int k = model_.row_ptr[r]; k < model_.row_ptr[r + 1]; ++k) {
      const int body = model_.row_bodies[k];
      const double* g = jv + outer[r] + 6 * (k - model_.row_ptr[r]);
      const double* xb = x.data() + 6 * body;
      double* tb = top.data() + 6 * body;
      for (int c = 0; c < 6; ++c) {
        s += g[c] * xb[c];
        tb[c] += g[c] * yr;  // y is zero on switched-off rows
      }
      if (bounds) {
        double* ab = bound_top->data() + 6 * body;
        for (int c = 0; c < 6; ++c) {
          sa += std::abs(g[c] * xb[c]);
          ab[c] += std::abs(g[c] * yr);
        }
      }
    }
    bottom(r) = b(r) - s;
    if (bounds) (*bound_bottom)(r) = row_residual_gamma_[r] * (std::abs(b(r)) + sa);
  }
  top = a - top;
  if (bounds)
    for (int b_ = 0; b_ < model_.nb(); ++b_)
      bound_top->segment<6>(6 * b_) = body_residual_gamma_[b_] * (bound_top->segment<6>(6 * b_) + a.segment<6>(6 * b_).cwiseAbs());
}

void KktSolver::solve_regularized(const VecX& a, const VecX& b, VecX& x, VecX& y) {
  if (augmented_) {
    for (int i = 0; i < n_; ++i) rhs_(perm_[i]) = a(i);
    for (int r = 0; r < m_; ++r) rhs_(perm_[n_ + r]) = b(r);
    if (block_) {
      block_ldlt_.solve(rhs_.data());
      sol_.swap(rhs_);
    } else {
      sol_ = ldlt_kkt_.solve(rhs_);
    }
    x.resize(n_);
    y.resize(m_);
    for (int i = 0; i < n_; ++i) x(i) = sol_(perm_[i]);
    for (int r = 0; r < m_; ++r) y(r) = sol_(perm_[n_ + r]);
    return;
  }
  // Schur: S y = Φ_q M⁻¹ a − b, x = M⁻¹ (a − Φ_qᵀ y).
  VecX Ma(n_);
  for (int k = 0; k < model_.nb(); ++k) Ma.segment<6>(6 * k) = Minv_[k] * a.segment<6>(6 * k);
  rhs_ = *J_ * Ma - b;
  for (int r = 0; r < m_; ++r)
    if (!active_[r]) rhs_(r) = 0.0;
  y = ldlt_schur_.solve(rhs_);
  const VecX r = a - J_->transpose() * y;
  x.resize(n_);
  for (int k = 0; k < model_.nb(); ++k) x.segment<6>(6 * k) = Minv_[k] * r.segment<6>(6 * k);
}

void KktSolver::solve(const VecX& a, const VecX& b, VecX& x, VecX& y) {
  last_released_ = false;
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
  // Iterative refinement against the unregularized system: each step shrinks the regularization's
  // bias in a direction of eigenvalue σ by θ/(σ+θ) (header). It stops when the residual is at its
  // rounding level (nothing left to refine), or when it no longer halves — then the remaining
  // residual lies in released directions (σ ≲ θ), which is recorded (last_solve_released) — or
  // after 10 steps (θ/σ ≤ 1/2 reaches u = 2⁻⁵³ in at most 53; 10 covers σ ≥ 40 θ to rounding).
  // The rounding level is taken at the first solution and kept (forming it, the absolute values of
  // every product, costs as much as the residual): in the directions the regularization does not
  // release, later iterates differ from the first by its bias, a relative √u, so the level they
  // would give is the same to 1e-8 of itself. In released directions y may still move; there the
  // halving test below, not this level, ends the refinement.
  double previous = std::numeric_limits<double>::infinity();
  double level_top = 0.0, level_bottom = 0.0;
  for (int k = 0; k < 10; ++k) {
    if (k == 0) {
      residual(a, b_masked_, x, y, top_, bottom_, &top_abs_, &bottom_abs_);
      level_top = top_abs_.maxCoeff();
      level_bottom = bottom_abs_.maxCoeff();
    } else {
      residual(a, b_masked_, x, y, top_, bottom_, nullptr, nullptr);
    }
    // Normwise per block (forces; constraint rates): a solve is accurate to rounding relative to
    // the largest terms of its block, not to every small component (Higham §7.1).
    const double rt = top_.cwiseAbs().maxCoeff(), rb = bottom_.cwiseAbs().maxCoeff();
    if (rt <= level_top && rb <= level_bottom) return;
    const double res = std::max(rt, rb);
    if (!(res < 0.5 * previous)) {
      last_released_ = regularization_ == Regularization::Release;
      return;
    }
    previous = res;
    solve_regularized(top_, bottom_, dx_, dy_);
    x += dx_;
    y += dy_;
    ++refinements_;
  }
}

}  // namespace loopsim
