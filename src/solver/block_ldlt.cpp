#include "solver/block_ldlt.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace loopsim {

namespace {

// dst (rows × cols, leading dimension ld) −= A Bᵀ, A (rows × s) and B (cols × s) with leading
// dimension h: the update of one block by one panel. Column by column, the column's sums in
// registers; rows fixed at compile time for the block sizes that occur (a joint's ≤ 6 rows, a
// body's 6 coordinates). For a diagonal block the whole square is updated: its upper part is never
// read (the panel factorization reads rows ≥ the column), and the loop stays fixed.
template <int Rows>
void subtract_product_fixed(double* dst, int ld, const double* A, const double* B, int h, int s, int cols) {
  for (int c = 0; c < cols; ++c) {
    double acc[Rows] = {};
    for (int p = 0; p < s; ++p) {
      const double f = B[c + p * h];
      const double* a = A + p * h;
      for (int r = 0; r < Rows; ++r) acc[r] += a[r] * f;
    }
    double* col = dst + c * ld;
    for (int r = 0; r < Rows; ++r) col[r] -= acc[r];
  }
}

// Calls f.template operator()<N>() for N = n when 1 ≤ n ≤ 6 (the block sizes that occur: a body's
// six coordinates, a joint's ≤ 6 rows) and returns true; false otherwise (the generic loops then).
template <int N = 1, class F>
bool with_fixed(int n, F&& f) {
  if constexpr (N > 6) {
    return false;
  } else {
    if (n == N) {
      f.template operator()<N>();
      return true;
    }
    return with_fixed<N + 1>(n, f);
  }
}

void subtract_product(double* dst, int ld, const double* A, const double* B, int h, int s, int rows, int cols) {
  if (with_fixed(rows, [&]<int Rows>() { subtract_product_fixed<Rows>(dst, ld, A, B, h, s, cols); })) return;
  for (int c = 0; c < cols; ++c) {
    double* col = dst + c * ld;
    for (int p = 0; p < s; ++p) {
      const double f = B[c + p * h];
      const double* a = A + p * h;
      for (int r = 0; r < rows; ++r) col[r] -= a[r] * f;
    }
  }
}

}  // namespace

void BlockLdlt::analyze(const std::vector<int>& block_start, const std::vector<std::pair<int, int>>& lower) {
  const int nblocks = static_cast<int>(block_start.size()) - 1;
  n_ = nblocks >= 0 ? block_start.back() : 0;
  block_of_.assign(n_, -1);
  for (int J = 0; J < nblocks; ++J) {
    if (block_start[J + 1] <= block_start[J]) throw std::invalid_argument("BlockLdlt: empty block");
    for (int i = block_start[J]; i < block_start[J + 1]; ++i) block_of_[i] = J;
  }
  // Block structure below each diagonal block: A's pattern, then the block elimination tree's fill
  // (eliminating J joins all blocks of its structure; its parent, the first of them, inherits them).
  std::vector<std::vector<int>> structure(nblocks);
  for (const auto& [i, j] : lower) {
    if (i < j || i >= n_ || j < 0) throw std::invalid_argument("BlockLdlt: entry outside the lower triangle");
    const int I = block_of_[i], J = block_of_[j];
    if (I != J) structure[J].push_back(I);
  }
  for (int J = 0; J < nblocks; ++J) {
    auto& s = structure[J];
    std::sort(s.begin(), s.end());
    s.erase(std::unique(s.begin(), s.end()), s.end());
    if (s.empty()) continue;
    auto& p = structure[s.front()];
    p.insert(p.end(), s.begin() + 1, s.end());
    // The parent is sorted when its turn comes (it comes after J).
  }
  panels_.assign(nblocks, {});
  row_index_.clear();
  int offset = 0;
  for (int J = 0; J < nblocks; ++J) {
    Panel& P = panels_[J];
    P.start = block_start[J];
    P.size = block_start[J + 1] - block_start[J];
    P.rows = static_cast<int>(row_index_.size());
    for (int i = P.start; i < P.start + P.size; ++i) row_index_.push_back(i);
    for (int I : structure[J])
      for (int i = block_start[I]; i < block_start[I + 1]; ++i) row_index_.push_back(i);
    P.height = static_cast<int>(row_index_.size()) - P.rows;
    P.offset = offset;
    offset += P.height * P.size;
  }
  // Row of block I's first unknown in panel K (I in K's structure, or I == K).
  auto row_in = [&](int K, int I) {
    if (I == K) return 0;
    const auto& s = structure[K];
    const auto it = std::lower_bound(s.begin(), s.end(), I);
    if (it == s.end() || *it != I) throw std::logic_error("BlockLdlt: fill outside the structure");
    int row = panels_[K].size;
    for (auto k = s.begin(); k != it; ++k) row += block_start[*k + 1] - block_start[*k];
    return row;
  };
  updates_.clear();
  for (int J = 0; J < nblocks; ++J) {
    Panel& P = panels_[J];
    P.updates_begin = static_cast<int>(updates_.size());
    const auto& s = structure[J];
    int ra = P.size;
    for (size_t a = 0; a < s.size(); ++a) {
      const int I = s[a], size_i = block_start[I + 1] - block_start[I];
      int rb = P.size;
      for (size_t b = 0; b <= a; ++b) {
        const int K = s[b], size_k = block_start[K + 1] - block_start[K];
        const Panel& Q = panels_[K];
        updates_.push_back({Q.offset + row_in(K, I), Q.height, ra, size_i, rb, size_k});
        rb += size_k;
      }
      ra += size_i;
    }
    P.updates_end = static_cast<int>(updates_.size());
  }
  a_ = VecX::Zero(offset);
  l_ = VecX::Zero(offset);
  d_ = VecX::Zero(n_);
  dinv_ = VecX::Zero(n_);
  int widest = 0, tallest = 0;
  for (const Panel& P : panels_) {
    widest = std::max(widest, P.height * P.size);
    tallest = std::max(tallest, P.height);
  }
  w_ = VecX::Zero(widest);
  xs_ = VecX::Zero(tallest);
}

int BlockLdlt::index(int i, int j) const {
  if (i < j || j < 0 || i >= n_) return -1;
  const int J = block_of_[j];
  const Panel& P = panels_[J];
  const int* rows = row_index_.data() + P.rows;
  const int* at = std::lower_bound(rows, rows + P.height, i);
  if (at == rows + P.height || *at != i) return -1;
  return P.offset + (j - P.start) * P.height + static_cast<int>(at - rows);
}

bool BlockLdlt::factorize() {
  std::copy(a_.data(), a_.data() + a_.size(), l_.data());
  double* L = l_.data();
  double* d = d_.data();
  double* W = w_.data();
  for (const Panel& P : panels_) {
    const int s = P.size, h = P.height;
    double* C = L + P.offset;
    // The panel's columns, left-looking: C(i, k) −= Σ_{p<k} L(i, p) d_p L(k, p), then scaled by 1/d_k.
    for (int k = 0; k < s; ++k) {
      double* ck = C + k * h;
      for (int p = 0; p < k; ++p) {
        const double* cp = C + p * h;
        const double f = d[P.start + p] * cp[k];
        for (int i = k; i < h; ++i) ck[i] -= cp[i] * f;
      }
      const double dk = ck[k];
      if (dk == 0.0 || !std::isfinite(dk)) return false;
      d[P.start + k] = dk;
      const double inv = 1.0 / dk;
      dinv_[P.start + k] = inv;
      for (int i = k + 1; i < h; ++i) ck[i] *= inv;
    }
    if (P.updates_begin == P.updates_end) continue;
    // W = L_below D_J (same layout as the panel), then every block (I, K) −= L_IJ (L_KJ D_J)ᵀ.
    for (int p = 0; p < s; ++p) {
      const double dp = d[P.start + p];
      for (int i = s; i < h; ++i) W[i + p * h] = C[i + p * h] * dp;
    }
    for (int u = P.updates_begin; u < P.updates_end; ++u) {
      const Update& U = updates_[u];
      subtract_product(L + U.dest, U.ld, C + U.ra, W + U.rb, h, s, U.size_i, U.size_k);
    }
  }
  return true;
}

namespace {

// One panel's part of the forward substitution, S = its columns: x_J ← L_JJ⁻¹ x_J (unit lower, in
// place), then x_i −= Σ_k L(i, k) x_k for each row i below (rows: their unknowns). The loops over the
// panel's columns are unrolled, and each row below is one independent sum.
template <int S>
void forward_panel(double* x, double* xj, const double* C, const int* rows, int h) {
  double v[S];
  for (int k = 0; k < S; ++k) v[k] = xj[k];
  for (int k = 0; k < S; ++k)
    for (int i = k + 1; i < S; ++i) v[i] -= C[i + k * h] * v[k];
  for (int k = 0; k < S; ++k) xj[k] = v[k];
  for (int i = S; i < h; ++i) {
    double acc = 0.0;
    for (int k = 0; k < S; ++k) acc += C[i + k * h] * v[k];
    x[rows[i]] -= acc;
  }
}

// Its part of the backward substitution: x_k −= Σ_i L(i, k) x_i over the rows below, then
// x_J ← L_JJ⁻ᵀ x_J; S independent sums over the rows.
template <int S>
void backward_panel(const double* x, double* xj, const double* C, const int* rows, int h) {
  double acc[S] = {};
  for (int i = S; i < h; ++i) {
    const double xi = x[rows[i]];
    for (int k = 0; k < S; ++k) acc[k] += C[i + k * h] * xi;
  }
  double v[S];
  for (int k = 0; k < S; ++k) v[k] = xj[k] - acc[k];
  for (int k = S - 1; k >= 0; --k)
    for (int i = k + 1; i < S; ++i) v[k] -= C[i + k * h] * v[i];
  for (int k = 0; k < S; ++k) xj[k] = v[k];
}

}  // namespace

void BlockLdlt::solve(double* x) {
  const double* L = l_.data();
  double* t = xs_.data();
  for (const Panel& P : panels_) {
    const int s = P.size, h = P.height;
    const double* C = L + P.offset;
    const int* rows = row_index_.data() + P.rows;
    double* xj = x + P.start;
    if (with_fixed(s, [&]<int S>() { forward_panel<S>(x, xj, C, rows, h); })) continue;
    for (int k = 0; k < s; ++k) {
      const double* ck = C + k * h;
      for (int i = k + 1; i < s; ++i) xj[i] -= ck[i] * xj[k];
    }
    for (int i = s; i < h; ++i) t[i] = 0.0;
    for (int k = 0; k < s; ++k) {
      const double* ck = C + k * h;
      const double xk = xj[k];
      for (int i = s; i < h; ++i) t[i] += ck[i] * xk;
    }
    for (int i = s; i < h; ++i) x[rows[i]] -= t[i];
  }
  for (int i = 0; i < n_; ++i) x[i] *= dinv_[i];
  for (auto it = panels_.rbegin(); it != panels_.rend(); ++it) {
    const Panel& P = *it;
    const int s = P.size, h = P.height;
    const double* C = L + P.offset;
    const int* rows = row_index_.data() + P.rows;
    double* xj = x + P.start;
    if (with_fixed(s, [&]<int S>() { backward_panel<S>(x, xj, C, rows, h); })) continue;
    for (int k = 0; k < s; ++k) {
      double acc = 0.0;
      for (int i = s; i < h; ++i) acc += C[i + k * h] * x[rows[i]];
      xj[k] -= acc;
    }
    for (int k = s - 1; k >= 0; --k) {
      const double* ck = C + k * h;
      double acc = xj[k];
      for (int i = k + 1; i < s; ++i) acc -= ck[i] * xj[i];
      xj[k] = acc;
    }
  }
}

}  // namespace loopsim
