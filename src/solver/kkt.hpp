// The saddle-point system behind Eqs. 17, 21 and 23 (DESIGN.md §4):
//
//     [ M   Φ_qᵀ ] [ x ]   [ a ]
//     [ Φ_q  0   ] [ y ] = [ b ]          M = diag(m_i I₃, J'_i) constant, Φ_q (ncn × 6nb) sparse.
//
// Two factorizations, chosen by Scene solver.linear and compared in the benchmarks:
//  * Augmented (kkt, and kkt-simplicial): the whole matrix, regularized to the quasi-definite
//        [ M + ρI   Φ_qᵀ ]
//        [ Φ_q     −δI   ]
//    and factored LDLᵀ without pivoting (stable for quasi-definite matrices, Vanderbei 1995) in an
//    elimination order computed once per model: bodies by greedy minimum degree on the graph of
//    bodies that share a row (so the most connected body, a chassis, goes last); after each body's
//    six coordinates come the rows whose bodies are then all eliminated, and the rows of one joint
//    that links it to bodies still to come (as a tree body carries the joint to its parent). Every
//    pivot of a body is positive (M), every pivot of a row negative (a Schur complement), so δ only
//    guards rank-deficient instants, and the work follows the number of joints.
//    kkt factors it with BlockLdlt (block_ldlt.hpp): blocks are a body's six coordinates and each
//    run of one joint's rows in that order (kkt_block_starts), the block structure and its updates
//    fixed in the constructor, dense loops on small panels per factorization. kkt-simplicial
//    factors the same matrix, entry for entry, with Eigen's SimplicialLDLT (natural ordering: the
//    order above); kept to compare against. Both are the unpivoted LDLᵀ in the same order, so their
//    pivots D (weakest_row) agree to rounding; on the J-turn the block path is 2.2× faster to
//    factor and its channels differ from the simplicial path's by 5e-9 of their range, as much as
//    a one-ulp change of the initial speed moves them (2.4e-9): kkt is the block path.
//  * Schur: S = Φ_q M⁻¹ Φ_qᵀ + δI (pattern: rows sharing a body, fixed per model), LDLᵀ, then
//    x = M⁻¹(a − Φ_qᵀ y). Simple, but all rows of the joints on one body couple densely in S.
// The regularization keeps redundant rows (rank-deficient Φ_q) from breaking the factorization:
// a redundant direction of y gets a bounded value and x is unaffected (Φ_qᵀ annihilates it).
// Rows known to be redundant everywhere (found at assembly, like `loopsim check` reports them) can
// be switched off (set_active_rows): their multipliers are zero and their right-hand sides ignored,
// which keeps Φ_q of full rank at regular poses — and Newton's iteration quadratic (at a solution
// where Φ_q is rank-deficient it converges only linearly).
//
// Regularization, per row (common/numerics.hpp): δ_r = θ · d_r with d_r = Σ_k (Φ_q)_rk² w_k the
// row's own diagonal in the metric w_k = min((M⁻¹)_kk, W⁻¹_kk), W = m_max·diag(I₃, L² I₃) per body:
// the model's heaviest mass and characteristic length (assembly.hpp), the metric in which the
// assembly and the rank analysis measure rows. So δ is unit-free and decided by geometry:
//  * relative to the row itself, not the largest row: with one δ for all rows relative to the
//    largest diagonal of Φ_q M⁻¹ Φ_qᵀ, the axis rows of the IFToMM four-bar's slender bars (1/J' of
//    10⁶) set δ ≈ 2·10⁻⁷ of the point rows' scale, and the velocity projection floored at
//    π ≈ 3·10⁻⁸ at every horizontal pass;
//  * in lengths, not inertias: in the M⁻¹ metric alone the radial row of a point-mass pendulum
//    (J' = 10⁻⁹) has 10⁻⁹ of its own diagonal and would look dependent although it carries the rod's
//    tension; the minimum with M⁻¹ keeps δ below the mass metric's for bodies heavier than W says.
// A direction of the constraint rows is released when its eigenvalue in the regularized solve is
// below δ: geometrically (for bodies as heavy as the heaviest) when Φ_q's rows, measured in W, are
// dependent to within θ; for lighter bodies the threshold is smaller by their mass ratio.
// θ depends on what the factorization is for (Regularization):
//  * Release, θ = √u: for Eq. 23 and Eq. 21. Iterative refinement against the unregularized matrix
//    converges in every direction whose eigenvalue σ is well above its δ, at the rate δ/(σ+δ) per
//    step; directions with σ ≪ δ — the rows that become dependent at a singular pose — are
//    released: their multipliers stay bounded instead of growing like 1/σ.
//  * Exact, θ = γ_n: for Eq. 17 (and checks): every row is enforced; the guard only keeps a pivot
//    that is exactly zero finite.
// ρ = 1e-12 × (largest diagonal of M) keeps a singular J' (planar idealizations) factorizable.
#pragma once

#include <Eigen/SparseCholesky>
#include <array>
#include <vector>

#include "model/solver_settings.hpp"
#include "dynamics/constraints.hpp"
#include "solver/block_ldlt.hpp"
#include "model/model.hpp"

namespace loopsim {

enum class Regularization { Release, Exact };

// The augmented system's elimination order (described above): perm[i] is the position of unknown
// i (body coordinates 0..6nb-1, then rows) in the factored matrix.
std::vector<int> kkt_elimination_order(const Model& model);
// The blocks of the block LDLᵀ in that order (BlockLdlt::analyze's block_start): each body's six
// coordinates, and each run of consecutive rows of one owner (joint or coupling).
std::vector<int> kkt_block_starts(const Model& model, const std::vector<int>& perm);

class KktSolver {
 public:
  KktSolver(const Model& model, LinearSolverKind kind);
  // Numeric factorization for the current Φ_q (its pattern is the model's). Returns false when
  // the factorization breaks down (not expected with the regularization; reported, not hidden).
  bool factorize(const RowSparse& J, Regularization regularization = Regularization::Release);
  Regularization regularization() const { return regularization_; }
  // The Φ_q the last factorize() was given (solve() refines against its current values), or null.
  const RowSparse* factored_jacobian() const { return J_; }
  // Rows switched off (0) or on (1), ncn entries; all on by default. Call before factorize().
  void set_active_rows(const std::vector<char>& active);
  const std::vector<char>& active_rows() const { return active_; }
  // Solves for the last factorized Φ_q; a is 6nb, b is ncn.
  void solve(const VecX& a, const VecX& b, VecX& x, VecX& y);
  // Whether the last solve's refinement stopped above the rounding level of its residual because
  // the residual no longer halved: the regularization is then holding back a direction with
  // σ ≲ θ (a released row, near a singular pose) rather than rounding.
  bool last_solve_released() const { return last_released_; }
  // The active row whose pivot is smallest relative to its own scale (δ_r / θ) in the last
  // factorization: the row most nearly dependent on the rows before it. ratio receives that
  // relative pivot (~1 for an independent row, → 0 at a singular pose). −1 when no row is active.
  int weakest_row(double* ratio) const;
  long factorizations() const { return factorizations_; }
  long refinements() const { return refinements_; }
  LinearSolverKind kind() const { return kind_; }
  // For tests and comparisons (augmented kinds only; allocate): the regularized matrix the last
  // factorize() factored, dense, unknowns in natural order (coordinates, then rows); its pivots D
  // per unknown in natural order; the elimination order (kkt_elimination_order).
  MatX regularized_matrix() const;
  VecX pivots() const;
  const std::vector<int>& elimination_order() const { return perm_; }

 private:
  using ColSparse = Eigen::SparseMatrix<double>;
  const Model& model_;
  LinearSolverKind kind_;
  int n_, m_;
  std::vector<Eigen::Matrix<double, 6, 6>> M_, Minv_;  // per body
  const RowSparse* J_ = nullptr;
  bool augmented_ = false;                         // kkt or kkt-simplicial: the augmented matrix
  bool block_ = false;                             // kkt: factored by BlockLdlt, not SimplicialLDLT
  ColSparse K_;                                    // augmented matrix or Schur complement (lower)
  BlockLdlt block_ldlt_;                           // kkt: the augmented matrix and its factor
  double* kv_ = nullptr;                           // the values j_to_k_ and dual_diag_ index
  std::vector<int> j_to_k_;                        // augmented: Φ_q value k -> K value index
  std::vector<int> dual_diag_;                     // K value indices of the −δ (or +δ) diagonal
  // Schur: for each body, the rows touching it and their slots; pairs mapped to K values.
  struct SchurPair {
    int body, row_a, slot_a, row_b, slot_b, k;
  };
  std::vector<SchurPair> schur_pairs_;
  std::vector<int> perm_;                          // augmented: position of each unknown in K
  Eigen::SimplicialLDLT<ColSparse, Eigen::Upper, Eigen::NaturalOrdering<int>> ldlt_kkt_;
  Eigen::SimplicialLDLT<ColSparse, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt_schur_;
  double rho_ = 0.0;
  double w_translation_ = 1.0, w_rotation_ = 1.0;  // W⁻¹ per coordinate: 1/m_max, 1/(m_max L²)
  std::vector<double> delta_;                      // δ_r per row (ncn)
  // Per body and coordinate, the metric of δ_r (header): (M⁻¹)_kk (Exact), min((M⁻¹)_kk, W⁻¹_kk) (Release).
  std::vector<std::array<double, 6>> exact_weight_, release_weight_;
  std::vector<double> row_exact_threshold_;        // γ_n per row: n the row's terms
  std::vector<double> row_residual_gamma_, body_residual_gamma_;  // rounding of residual entries
  Regularization regularization_ = Regularization::Release;
  bool last_released_ = false;
  long factorizations_ = 0;
  long refinements_ = 0;
  VecX rhs_, sol_, b_masked_, top_, bottom_, dx_, dy_, top_abs_, bottom_abs_;  // scratch of solve()
  std::vector<char> active_;
  std::vector<int> k_row_;                         // augmented: row of each Φ_q value

  // out = rhs − K z (unregularized) and, when bound_top is given, bound = γ·(|rhs| + |K||z|), the
  // rounding level of out.
  void residual(const VecX& a, const VecX& b, const VecX& x, const VecX& y, VecX& out_top, VecX& out_bottom,
                VecX* bound_top, VecX* bound_bottom) const;
  void solve_regularized(const VecX& a, const VecX& b, VecX& x, VecX& y);
};

}  // namespace loopsim
