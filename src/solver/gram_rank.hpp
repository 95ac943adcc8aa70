// Rank and redundant rows of a sparse matrix, rows taken in order (DESIGN.md §3: "redundant rows
// are detected with a rank-revealing factorization, reported by name").
//
// Row r is redundant when it lies, to within `tolerance`, in the span of the rows before it that
// were kept: its distance from that span, relative to its own norm, is at most √tolerance. That is
// Gram–Schmidt in model order (tree joints, then loops, then couplings, so that a redundant row is
// a loop's and not a tree joint's), computed as the LDLᵀ factorization of the Gram matrix
// G = A Aᵀ in the natural order: the pivot d_r of row r is the squared distance of row r from the
// span of the kept rows before it, so the test is d_r ≤ tolerance · G_rr, and a redundant row is
// dropped from the factorization (every later row is measured against the kept rows only).
//
// The factorization is sparse and up-looking (row by row, as Davis's LDL: each row of L is a
// sparse triangular solve over the elimination tree of G), so memory and time follow the fill of
// G in model order: linear along chains (measured on the IFToMM four-bar chain up to N = 10 000).
// Forming G squares the condition number; the pivots carry an absolute error of about u·G_rr,
// far below the tolerance (10⁻⁸ of G_rr: a distance of 10⁻⁴ of the row's norm).
#pragma once

#include <Eigen/SparseCore>
#include <vector>

namespace loopsim {

struct GramRank {
  int rank = 0;
  std::vector<int> redundant;  // rows dropped, increasing
};

// A: rows to analyse (any storage order); tolerance on d_r / G_rr.
GramRank gram_rank(const Eigen::SparseMatrix<double, Eigen::RowMajor>& A, double tolerance);

}  // namespace loopsim
