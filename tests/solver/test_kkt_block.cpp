// The block LDLᵀ of the augmented KKT matrix (solver/block_ldlt.hpp, "kkt") against a dense
// reference of the same explicit matrix and against Eigen's SimplicialLDLT in the same order
// ("kkt-simplicial", the factorization it replaces), on a matrix of models: the pendulum, the
// four-bar chain N = 1..10, the 18-body vehicle, the Bricard and Andrews benchmarks.
//
// Tolerances, from rounding analysis (u = 2⁻⁵³, γ_k = k u / (1 − k u), N = 6 nb + ncn unknowns):
//  * Backward error. An LDLᵀ factorization without pivoting and its triangular solves give an x̂
//    with (A + ΔA) x̂ = b, |ΔA| ≤ γ_{3N} |L̂||D̂||L̂ᵀ| (Higham, Accuracy and Stability, Thm 9.4 for
//    LU with U = D Lᵀ, and §11.1 for LDLᵀ), so ‖b − A x̂‖∞ ≤ γ_{3N} ‖|L||D||Lᵀ||x̂|‖∞. |L||D||Lᵀ|
//    is taken from the simplicial factor (it differs from the block one by rounding: second order);
//    a factor 2 covers that. The bound is rigorous, not fitted: a wrong factor entry anywhere
//    (a missed fill block, a wrong update) leaves a residual of the order of that entry.
//  * Forward error against the dense reference (FullPivLU of the same matrix): both solutions
//    have normwise backward errors η ≤ γ_{3N} g (g = ‖|L||D||Lᵀ|‖∞ / ‖A‖∞, the growth, for the
//    LDLᵀ; a few u for full pivoting), so ‖x̂ − x_ref‖∞ / ‖x_ref‖∞ ≤ 2 κ∞(A) · 2 γ_{3N} g.
//  * Pivots. d_k is the Schur complement a_kk − a_kᵀ A_{k−1}⁻¹ a_k of the leading block. A
//    factorization computes the exact pivots of some A + ΔA, |ΔA| ≤ γ_{3N} |L||D||Lᵀ|, and to first
//    order δd_k = Δa_kk − 2 wᵀ Δa_k + wᵀ ΔA_{k−1} w with w = A_{k−1}⁻¹ a_k = L_{k−1}⁻ᵀ l_k (l_k: row k
//    of L), so |δd_k| ≤ γ_{3N} vᵀ (|L||D||Lᵀ|)_{1:k,1:k} v, v = (|w|, 1). Two factorizations differ
//    by at most twice that; we allow 4× (second order, and |L||D||Lᵀ| taken from the reference).
//    w carries the conditioning of the leading block: it is large where a row is nearly dependent
//    on earlier ones, exactly where a pivot is the small difference of large terms.
//  * weakest_row: the ratio of row r is |d_r| θ / δ_r, so its tolerance is the pivot's times θ/δ_r;
//    the rows named must be the same, or (a tie: the pendulum's equal rows) rows whose ratios are
//    within that tolerance of each other.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>
#include <map>
#include <limits>
#include <random>

#include "common/numerics.hpp"
#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"
#include "model/model_builder.hpp"
#include "solver/assembly.hpp"
#include "solver/block_ldlt.hpp"
#include "solver/kkt.hpp"
#include "solver/mobility.hpp"
#include "test_util.hpp"
#include "chain_models.hpp"  // tools/bench

namespace loopsim {
namespace {

using numerics::gamma;

Model load(const std::string& path) {
  Diagnostics d;
  return load_model(path, {}, d);
}

// The four-bar chains of tools/bench/bench_solver.cpp.
using chain_models::four_bar_chain;

struct Case {
  std::string name;
  Model model;
  VecX q;
};

// Each model at an assembled pose (the chain at a crank angle of 45°, closed by construction).
std::vector<Case> cases() {
  std::vector<Case> out;
  auto add = [&](const std::string& name, Model m, VecX q) {
    assemble_positions(m, q);
    out.push_back({name, std::move(m), std::move(q)});
  };
  for (const char* f : {"benchmarks/pendulum.urdf", "vehicle/vehicle_18.urdf", "benchmarks/bricard.urdf", "benchmarks/andrews.urdf"}) {
    Model m = load(test::models(f));
    VecX q = forward_kinematics(m);
    add(f, std::move(m), std::move(q));
  }
  for (int n = 1; n <= 10; ++n) {
    Model m = four_bar_chain(n);
    std::map<std::string, double> angles;
    for (int k = 0; k <= n; ++k) angles["pivot" + std::to_string(k)] = M_PI / 4;
    for (int k = 0; k < n; ++k) angles["hang" + std::to_string(k)] = -M_PI / 4;
    VecX q = forward_kinematics(m, angles);
    add("four-bar chain N=" + std::to_string(n), std::move(m), std::move(q));
  }
  return out;
}

RowSparse jacobian(const Model& m, const VecX& q) {
  ConstraintWorkspace ws(m);
  VecX phi;
  RowSparse J = make_constraint_jacobian(m);
  evaluate_constraints(m, q, ws, phi, &J);
  return J;
}

MatX permuted(const MatX& A, const std::vector<int>& perm) {
  MatX P(A.rows(), A.cols());
  for (int i = 0; i < A.rows(); ++i)
    for (int j = 0; j < A.cols(); ++j) P(perm[i], perm[j]) = A(i, j);
  return P;
}

// The dense reference factorization: textbook LDLᵀ without pivoting of the permuted matrix (the
// order is the solver's), and |L||D||Lᵀ|, the scale of its rounding errors.
struct DenseLdlt {
  MatX L, LDL;  // L unit lower; |L||D||Lᵀ|
  VecX D;
  bool ok = false;
};
DenseLdlt dense_ldlt(const MatX& A) {
  const int N = static_cast<int>(A.rows());
  DenseLdlt s;
  s.L = MatX::Identity(N, N);
  s.D = VecX::Zero(N);
  for (int k = 0; k < N; ++k) {
    double d = A(k, k);
    for (int p = 0; p < k; ++p) d -= s.L(k, p) * s.L(k, p) * s.D(p);
    if (d == 0.0) return s;
    s.D(k) = d;
    for (int i = k + 1; i < N; ++i) {
      double v = A(i, k);
      for (int p = 0; p < k; ++p) v -= s.L(i, p) * s.D(p) * s.L(k, p);
      s.L(i, k) = v / d;
    }
  }
  s.ok = true;
  s.LDL = s.L.cwiseAbs() * s.D.cwiseAbs().asDiagonal() * s.L.cwiseAbs().transpose();
  return s;
}

// The first-order bound on the rounding error of each pivot, γ_{3N} vᵀ |L||D||Lᵀ| v (header).
VecX pivot_tolerance(const DenseLdlt& s) {
  const int N = static_cast<int>(s.D.size());
  VecX tol(N);
  for (int k = 0; k < N; ++k) {
    VecX v = VecX::Ones(k + 1);
    if (k > 0) {
      const VecX lk = s.L.row(k).head(k).transpose();
      v.head(k) = s.L.topLeftCorner(k, k).transpose().triangularView<Eigen::UnitUpper>().solve(lk).cwiseAbs();
    }
    tol(k) = 4.0 * gamma(3 * N) * v.dot(s.LDL.topLeftCorner(k + 1, k + 1) * v);
  }
  return tol;
}

// Each active row's ratio |d_r| θ / δ_r (Release: θ = √u) and its tolerance, from the solver's
// regularized matrix and pivots; inactive rows get +∞.
void row_ratios(const Model& m, const KktSolver& kkt, const VecX& tol, VecX& ratio, VecX& ratio_tol) {
  const MatX A = kkt.regularized_matrix();
  const VecX D = kkt.pivots();
  const int n = m.ngc();
  ratio.setConstant(m.ncn(), std::numeric_limits<double>::infinity());
  ratio_tol.setZero(m.ncn());
  for (int r = 0; r < m.ncn(); ++r) {
    if (!kkt.active_rows()[r]) continue;
    const double scale = numerics::kReleaseThreshold / -A(n + r, n + r);
    ratio(r) = std::abs(D(n + r)) * scale;
    ratio_tol(r) = tol(kkt.elimination_order()[n + r]) * scale;
  }
}

// weakest_row of the block path against the simplicial path's (Release).
void expect_same_weakest_row(const Model& m, const KktSolver& block, const KktSolver& simp) {
  const DenseLdlt s = dense_ldlt(permuted(simp.regularized_matrix(), simp.elimination_order()));
  ASSERT_TRUE(s.ok);
  const VecX tol = pivot_tolerance(s);
  VecX ratio, ratio_tol;
  row_ratios(m, simp, tol, ratio, ratio_tol);
  double rb = 0, rs = 0;
  const int wb = block.weakest_row(&rb), ws = simp.weakest_row(&rs);
  ASSERT_GE(wb, 0);
  ASSERT_GE(ws, 0);
  EXPECT_NEAR(rb, rs, ratio_tol(ws));
  if (wb != ws) {
    EXPECT_LE(ratio(wb) - ratio(ws), ratio_tol(wb) + ratio_tol(ws)) << "rows " << wb << " and " << ws;
  }
}

// BlockLdlt of the KKT matrix in the solver's own blocks and order, against the dense reference.
TEST(KktBlock, FactorsTheRegularizedMatrixToItsRoundingBounds) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (const Case& c : cases()) {
    const Model& m = c.model;
    const RowSparse J = jacobian(m, c.q);
    for (Regularization reg : {Regularization::Release, Regularization::Exact}) {
      SCOPED_TRACE(c.name + (reg == Regularization::Release ? " release" : " exact"));
      KktSolver block(m, LinearSolverKind::Augmented), simp(m, LinearSolverKind::AugmentedSimplicial);
      ASSERT_TRUE(block.factorize(J, reg));
      ASSERT_TRUE(simp.factorize(J, reg));
      const MatX A = block.regularized_matrix();
      // Both paths factor the same matrix, entry by entry.
      ASSERT_EQ((A - simp.regularized_matrix()).cwiseAbs().maxCoeff(), 0.0);
      const std::vector<int>& perm = block.elimination_order();
      const int N = static_cast<int>(A.rows());
      const MatX Ap = permuted(A, perm);
      const DenseLdlt s = dense_ldlt(Ap);
      ASSERT_TRUE(s.ok);

      // A BlockLdlt of its own on the dense pattern of the same matrix (every nonzero).
      BlockLdlt f;
      std::vector<std::pair<int, int>> lower;
      for (int j = 0; j < N; ++j)
        for (int i = j; i < N; ++i)
          if (Ap(i, j) != 0.0 || i == j) lower.emplace_back(i, j);
      f.analyze(kkt_block_starts(m, perm), lower);
      for (const auto& [i, j] : lower) f.values()[f.index(i, j)] = Ap(i, j);
      ASSERT_TRUE(f.factorize());

      VecX b(N);
      for (int i = 0; i < N; ++i) b(i) = uni(rng);
      VecX x = b;
      f.solve(x.data());
      const double bound = gamma(3 * N) * (s.LDL * x.cwiseAbs()).maxCoeff();
      const double residual = (b - Ap * x).cwiseAbs().maxCoeff();
      EXPECT_LE(residual, 2.0 * bound) << "residual " << residual << " bound " << bound;

      const VecX xref = Ap.fullPivLu().solve(b);
      const double kappa = Ap.cwiseAbs().rowwise().sum().maxCoeff() * Ap.inverse().cwiseAbs().rowwise().sum().maxCoeff();
      const double growth = std::max(1.0, s.LDL.rowwise().sum().maxCoeff() / Ap.cwiseAbs().rowwise().sum().maxCoeff());
      const double forward = (x - xref).cwiseAbs().maxCoeff() / xref.cwiseAbs().maxCoeff();
      EXPECT_LE(forward, 4.0 * kappa * gamma(3 * N) * growth) << "kappa " << kappa << " growth " << growth;

      // The pivots: the block factor's, the solver's (natural order) and Eigen's, within rounding.
      const VecX tol = pivot_tolerance(s);
      double worst = 0.0;
      for (int k = 0; k < N; ++k) {
        const double diff = std::abs(f.vectorD()(k) - s.D(k));
        worst = std::max(worst, diff / tol(k));
        EXPECT_LE(diff, tol(k)) << "pivot " << k;
      }
      const VecX Db = block.pivots(), Ds = simp.pivots();
      for (int i = 0; i < N; ++i) EXPECT_LE(std::abs(Db(i) - Ds(i)), tol(perm[i])) << i;
      if (reg == Regularization::Release) expect_same_weakest_row(m, block, simp);
      // Quasi-definite: positive pivots for the coordinates, negative for the rows.
      for (int i = 0; i < N; ++i) EXPECT_EQ(Db(i) > 0, i < m.ngc()) << i;
      std::printf("[measured] %-28s N=%3d residual/bound %.2g, forward/bound %.2g, pivots/bound %.2g\n", c.name.c_str(), N,
                  residual / bound, forward / (kappa * gamma(3 * N) * growth), worst);
      std::fflush(stdout);
    }
  }
}

// The whole solve (with iterative refinement against the unregularized matrix) against the
// simplicial path and against the dense solution of the unregularized system with the model's
// redundant rows switched off (as the simulator does; then it is nonsingular). Refinement stops at
// a residual within γ (|rhs| + |K||z|) per block (kkt.cpp): a backward error of a few γ_k, k the
// terms of the longest row, so the forward error is within κ∞(K) · 4 γ_N of the reference.
TEST(KktBlock, SolvesLikeTheSimplicialPathAndTheDenseReference) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const Model& m = c.model;
    const int n = m.ngc(), ncn = m.ncn();
    const RowSparse J = jacobian(m, c.q);
    std::vector<char> active(ncn, 1);
    for (int r : generic_rank(m, c.q).redundant_rows) active[r] = 0;
    KktSolver block(m, LinearSolverKind::Augmented), simp(m, LinearSolverKind::AugmentedSimplicial);
    block.set_active_rows(active);
    simp.set_active_rows(active);
    ASSERT_TRUE(block.factorize(J));
    ASSERT_TRUE(simp.factorize(J));
    expect_same_weakest_row(m, block, simp);

    VecX a(n), b(ncn);
    for (int i = 0; i < n; ++i) a(i) = uni(rng);
    for (int r = 0; r < ncn; ++r) b(r) = uni(rng);
    VecX xb, yb, xs, ys;
    block.solve(a, b, xb, yb);
    simp.solve(a, b, xs, ys);
    EXPECT_EQ(block.last_solve_released(), simp.last_solve_released());

    // Dense reference: [M Φ_aᵀ; Φ_a 0] over the active rows, unregularized.
    std::vector<int> rows;
    for (int r = 0; r < ncn; ++r)
      if (active[r]) rows.push_back(r);
    const int na = static_cast<int>(rows.size()), N = n + na;
    MatX K = MatX::Zero(N, N);
    const MatX Jd = MatX(J);
    for (int bd = 0; bd < m.nb(); ++bd) {
      K.block<3, 3>(6 * bd, 6 * bd) = m.bodies[bd].mass * Mat3::Identity();
      K.block<3, 3>(6 * bd + 3, 6 * bd + 3) = m.bodies[bd].inertia;
    }
    VecX rhs(N);
    rhs.head(n) = a;
    for (int k = 0; k < na; ++k) {
      K.block(n + k, 0, 1, n) = Jd.row(rows[k]);
      K.block(0, n + k, n, 1) = Jd.row(rows[k]).transpose();
      rhs(n + k) = b(rows[k]);
    }
    const VecX ref = K.fullPivLu().solve(rhs);
    const double kappa = K.cwiseAbs().rowwise().sum().maxCoeff() * K.inverse().cwiseAbs().rowwise().sum().maxCoeff();
    VecX zb(N), zs(N);
    zb.head(n) = xb;
    zs.head(n) = xs;
    for (int k = 0; k < na; ++k) {
      zb(n + k) = yb(rows[k]);
      zs(n + k) = ys(rows[k]);
    }
    const double scale = ref.cwiseAbs().maxCoeff(), tol = 4.0 * kappa * gamma(N);
    const double err_b = (zb - ref).cwiseAbs().maxCoeff() / scale, err_s = (zs - ref).cwiseAbs().maxCoeff() / scale;
    std::printf("[measured] %-28s kappa %.2g, error kkt %.2g, kkt-simplicial %.2g, bound %.2g\n", c.name.c_str(), kappa, err_b, err_s, tol);
    EXPECT_LE(err_b, tol);
    EXPECT_LE(err_s, tol);
    for (int r = 0; r < ncn; ++r)
      if (!active[r]) {
        EXPECT_EQ(yb(r), 0.0) << r;
      }
  }
}

// Redundant rows left on (the chain's three per loop, Bricard's): Φ_q is rank-deficient at every
// pose, and the regularization releases the dependent directions. The block path does what the
// simplicial one does: it factors, names the same weakest row (or one tied with it: the chain's
// loops are copies) with a ratio far below 1, reports the solve as released, and gives the same
// accelerations (x; y is bounded but not unique there, so its effect Φ_qᵀ y is compared).
TEST(KktBlock, RedundantRowsAreReleasedAsBefore) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  int singular = 0;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const Model& m = c.model;
    if (generic_rank(m, c.q).redundant_rows.empty()) continue;
    ++singular;
    const RowSparse J = jacobian(m, c.q);
    KktSolver block(m, LinearSolverKind::Augmented), simp(m, LinearSolverKind::AugmentedSimplicial);
    ASSERT_TRUE(block.factorize(J));
    ASSERT_TRUE(simp.factorize(J));
    double ratio_b = 0, ratio_s = 0;
    const int wb = block.weakest_row(&ratio_b);
    simp.weakest_row(&ratio_s);
    EXPECT_LT(ratio_b, 1e-6);  // the chain's loops are copies: their weakest rows tie
    expect_same_weakest_row(m, block, simp);
    // A consistent right-hand side (b in the range of Φ_q), as for the accelerations.
    VecX a(m.ngc()), v(m.ngc());
    for (int i = 0; i < m.ngc(); ++i) a(i) = uni(rng), v(i) = uni(rng);
    const VecX b = J * v;
    VecX xb, yb, xs, ys;
    block.solve(a, b, xb, yb);
    simp.solve(a, b, xs, ys);
    EXPECT_EQ(block.last_solve_released(), simp.last_solve_released());
    const double dx = (xb - xs).cwiseAbs().maxCoeff() / xs.cwiseAbs().maxCoeff();
    const VecX fb = J.transpose() * yb, fs = J.transpose() * ys;
    const double df = (fb - fs).cwiseAbs().maxCoeff() / fs.cwiseAbs().maxCoeff();
    // The released directions are solved to the regularization's level (√u relative), not to
    // rounding: the two paths agree to far better than that, but no better than κ u can promise.
    EXPECT_LE(dx, 1e-8) << dx;
    EXPECT_LE(df, 1e-8) << df;
    std::printf("[measured] %-28s weakest row %d ratio %.2g / %.2g, dx %.2g, dΦᵀy %.2g\n", c.name.c_str(), wb, ratio_b, ratio_s, dx, df);
  }
  EXPECT_GE(singular, 11);  // the ten chains and Bricard
}

// A small matrix by hand: three blocks with fill from the first into the (3, 2) block, which is
// zero in A; and a zero pivot, which is refused.
TEST(KktBlock, BlockLdltFillsAndRefusesAZeroPivot) {
  //   blocks {0,1}, {2}, {3,4}; A couples block 0 with 1 and with 2, so eliminating it fills (2, 1).
  MatX A(5, 5);
  A << 4, 1, 0, 1, 2,  //
      1, 5, 1, 0, 1,   //
      0, 1, -3, 0, 0,  //
      1, 0, 0, -2, 0,  //
      2, 1, 0, 0, -4;
  std::vector<std::pair<int, int>> lower;
  for (int j = 0; j < 5; ++j)
    for (int i = j; i < 5; ++i)
      if (A(i, j) != 0.0 || i == j) lower.emplace_back(i, j);
  BlockLdlt f;
  f.analyze({0, 2, 3, 5}, lower);
  EXPECT_GE(f.index(3, 2), 0);  // the fill block is stored
  for (const auto& [i, j] : lower) f.values()[f.index(i, j)] = A(i, j);
  ASSERT_TRUE(f.factorize());
  const VecX b = VecX::LinSpaced(5, 1.0, 5.0);
  VecX x = b;
  f.solve(x.data());
  EXPECT_LE((A * x - b).cwiseAbs().maxCoeff(), 1e-14 * (A.cwiseAbs() * x.cwiseAbs()).maxCoeff());
  const DenseLdlt s = dense_ldlt(A);
  ASSERT_TRUE(s.ok);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(f.vectorD()(k), s.D(k), 1e-14 * s.LDL(k, k)) << k;
  // The values are A's, not the factor's: a second factorization gives the same factor.
  ASSERT_TRUE(f.factorize());
  VecX x2 = b;
  f.solve(x2.data());
  EXPECT_EQ(x, x2);
  // d_1 = A_11 − l_10² d_0 = A_11 − 1/4 (exactly, in binary): zero for A_11 = 1/4.
  f.values()[f.index(1, 1)] = 0.25;
  EXPECT_FALSE(f.factorize());
}

}  // namespace
}  // namespace loopsim
