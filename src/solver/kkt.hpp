// The saddle-point system behind Eqs. 17, 21 and 23 (DESIGN.md §4):
//
//     [ M   Φ_qᵀ ] [ x ]   [ a ]
//     [ Φ_q  0   ] [ y ] = [ b ]          M = diag(m_i I₃, J'_i) constant, Φ_q (ncn × 6nb) sparse.
//
// Two factorizations, chosen by Scene solver.linear and compared in the benchmarks:
//  * Augmented (kkt): the whole matrix, regularized to the quasi-definite
//        [ M + ρI   Φ_qᵀ ]
//        [ Φ_q     −δI   ]
//    and factored LDLᵀ without pivoting (stable for quasi-definite matrices, Vanderbei 1995) in an
//    elimination order computed once per model: bodies by greedy minimum degree on the graph of
//    bodies that share a row (so the most connected body, a chassis, goes last); after each body's
//    six coordinates come the rows whose bodies are then all eliminated, and the rows of one joint
//    that links it to bodies still to come (as a tree body carries the joint to its parent). Every
//    pivot of a body is positive (M), every pivot of a row negative (a Schur complement), so δ only
//    guards rank-deficient instants, and the work follows the number of joints.
//  * Schur: S = Φ_q M⁻¹ Φ_qᵀ + δI (pattern: rows sharing a body, fixed per model), LDLᵀ, then
//    x = M⁻¹(a − Φ_qᵀ y). Simple, but all rows of the joints on one body couple densely in S.
// The regularization keeps redundant rows (rank-deficient Φ_q) from breaking the factorization:
// a redundant direction of y gets a bounded value and x is unaffected (Φ_qᵀ annihilates it).
// Rows known to be redundant everywhere (found at assembly, like `loopsim check` reports them) can
// be switched off (set_active_rows): their multipliers are zero and their right-hand sides ignored,
// which keeps Φ_q of full rank at regular poses — and Newton's iteration quadratic (at a solution
// where Φ_q is rank-deficient it converges only linearly).
// δ = 1e-10 × (largest diagonal of Φ_q M⁻¹ Φ_qᵀ) and ρ = 1e-12 × (largest diagonal of M);
// iterative refinement against the unregularized matrix removes their O(δ) bias where the system
// is nonsingular (that matters for Eqs. 17/21: their iterations re-solve for the full multipliers,
// so a bias in the solve would be a bias in the projected state).
#pragma once

#include <Eigen/SparseCholesky>
#include <vector>

#include "dynamics/constraints.hpp"
#include "model/model.hpp"

namespace loopsim {

enum class LinearSolverKind { Augmented, Schur };

// The augmented system's elimination order (described above): perm[i] is the position of unknown
// i (body coordinates 0..6nb-1, then rows) in the factored matrix.
std::vector<int> kkt_elimination_order(const Model& model);

class KktSolver {
 public:
  KktSolver(const Model& model, LinearSolverKind kind);
  // Numeric factorization for the current Φ_q (its pattern is the model's). Returns false when
  // the factorization breaks down (not expected with the regularization; reported, not hidden).
  bool factorize(const RowSparse& J);
  // Rows switched off (0) or on (1), ncn entries; all on by default. Call before factorize().
  void set_active_rows(const std::vector<char>& active);
  const std::vector<char>& active_rows() const { return active_; }
  // Solves for the last factorized Φ_q; a is 6nb, b is ncn.
  void solve(const VecX& a, const VecX& b, VecX& x, VecX& y);
  long factorizations() const { return factorizations_; }
  long refinements() const { return refinements_; }
  LinearSolverKind kind() const { return kind_; }

 private:
  using ColSparse = Eigen::SparseMatrix<double>;
  const Model& model_;
  LinearSolverKind kind_;
  int n_, m_;
  std::vector<Eigen::Matrix<double, 6, 6>> M_, Minv_;  // per body
  const RowSparse* J_ = nullptr;
  ColSparse K_;                                    // augmented matrix or Schur complement (lower)
  std::vector<int> j_to_k_;                        // augmented: Φ_q value k -> K value index
  std::vector<int> dual_diag_;                     // K value indices of the −δ (or +δ) diagonal
  std::vector<int> primal_diag_;                   // augmented: K value indices of M's diagonal
  // Schur: for each body, the rows touching it and their slots; pairs mapped to K values.
  struct SchurPair {
    int body, row_a, slot_a, row_b, slot_b, k;
  };
  std::vector<SchurPair> schur_pairs_;
  std::vector<int> perm_;                          // augmented: position of each unknown in K
  Eigen::SimplicialLDLT<ColSparse, Eigen::Upper, Eigen::NaturalOrdering<int>> ldlt_kkt_;
  Eigen::SimplicialLDLT<ColSparse, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt_schur_;
  double delta_ = 0.0, rho_ = 0.0;
  long factorizations_ = 0;
  long refinements_ = 0;
  VecX rhs_, sol_, b_masked_, top_, bottom_, dx_, dy_;  // scratch of solve(): no allocation per call
  std::vector<char> active_;
  std::vector<int> k_row_;                         // augmented: row of each Φ_q value

  void multiply_unregularized(const VecX& x, const VecX& y, VecX& out_top, VecX& out_bottom) const;
  void solve_regularized(const VecX& a, const VecX& b, VecX& x, VecX& y);
};

}  // namespace loopsim
