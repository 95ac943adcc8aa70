// A block-sparse (supernodal) LDLᵀ without pivoting, for a symmetric matrix whose unknowns come in
// small groups that share their sparsity: the augmented KKT matrix (kkt.hpp) in its fixed
// elimination order, where a body's six coordinates form one block and the rows of one joint
// another (≤ 6 rows typically).
//
// The factorization is the scalar one, L D Lᵀ = A with L unit lower triangular and D diagonal,
// computed in the given order without pivoting (so D is the same as that of any other unpivoted
// LDLᵀ of the same matrix in the same order — Eigen's SimplicialLDLT with the natural ordering —
// within rounding); only the bookkeeping is by blocks:
//  * analyze(), once per pattern: the block elimination tree and each block column's structure
//    (the blocks below its diagonal that are, or become, nonzero), stored as one dense panel per
//    block column (its diagonal block on top of its off-diagonal blocks, column-major); the list of
//    panel-to-panel updates with their destinations precomputed.
//  * factorize(), per matrix: copies A into the panels and, block column by block column, factors
//    the panel (a dense left-looking LDLᵀ of its columns) and subtracts L_IJ D_J L_KJᵀ from every
//    block (I, K) its structure reaches. No allocation, no index search.
//  * solve(): forward substitution, D⁻¹, backward substitution, in place.
// A block's structure is the union of its columns', so a panel stores the zeros inside its blocks
// too (e.g. the translational-rotational coupling of a body's mass matrix): a few more flops than a
// scalar factorization, in exchange for dense loops of fixed shape.
#pragma once

#include <utility>
#include <vector>

#include "common/math.hpp"

namespace loopsim {

class BlockLdlt {
 public:
  // block_start: the first unknown of each block, in factored order, then the size (so blocks
  // partition 0..n−1); lower: the structurally nonzero entries (i, j), i ≥ j, of A in that order
  // (duplicates allowed; the diagonal is always included).
  void analyze(const std::vector<int>& block_start, const std::vector<std::pair<int, int>>& lower);
  int size() const { return n_; }
  // Where entry (i, j), i ≥ j, of A is stored in values(); −1 if it is outside the block pattern.
  int index(int i, int j) const;
  // A's lower triangle in block storage (entries outside the given pattern are zero): written by
  // the caller; factorize() reads it and leaves it as it is.
  double* values() { return a_.data(); }
  const double* values() const { return a_.data(); }
  // L D Lᵀ = A without pivoting. False (and the factor unusable) at a zero or non-finite pivot.
  bool factorize();
  // x ← A⁻¹ x, x in factored order (n entries).
  void solve(double* x);
  // The pivots D, in factored order.
  const VecX& vectorD() const { return d_; }
  // Entries stored in the panels (the factor's size with the zeros inside its blocks).
  long stored_entries() const { return static_cast<long>(l_.size()); }

 private:
  struct Panel {
    int start = 0, size = 0, height = 0;  // first unknown, columns, rows (diagonal block + below)
    int offset = 0;                       // of its entries in l_ (column-major, leading dimension height)
    int rows = 0;                         // of its row indices in row_index_
    int updates_begin = 0, updates_end = 0;
  };
  // Subtract L_IJ D_J L_KJᵀ (rows ra.. and rb.. of panel J) from block (I, K) at l_[dest] (leading
  // dimension ld).
  struct Update {
    int dest, ld, ra, size_i, rb, size_k;
  };
  int n_ = 0;
  std::vector<Panel> panels_;
  std::vector<int> block_of_;      // unknown -> block
  std::vector<int> row_index_;     // per panel: the unknown of each of its rows
  std::vector<Update> updates_;
  VecX a_, l_, d_, dinv_, w_;      // A, the factor (panels), D, 1/D, scratch (a panel times D)
  VecX xs_;                        // scratch of solve(): x at a panel's rows
};

}  // namespace loopsim
