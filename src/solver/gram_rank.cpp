#include "solver/gram_rank.hpp"

#include <utility>

namespace loopsim {

GramRank gram_rank(const Eigen::SparseMatrix<double, Eigen::RowMajor>& A, double tolerance) {
  GramRank out;
  const int n = static_cast<int>(A.rows());
  if (n == 0) return out;
  // G = A Aᵀ, column-major with its full symmetric pattern (column k lists every row sharing a
  // column of A with row k).
  const Eigen::SparseMatrix<double> At = A.transpose();
  const Eigen::SparseMatrix<double> G = (A * At).pruned(0.0, 0.0);

  // Elimination tree of G (Liu's algorithm with path compression on the upper triangle).
  std::vector<int> parent(n, -1), ancestor(n, -1);
  for (int k = 0; k < n; ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(G, k); it; ++it) {
      for (int i = static_cast<int>(it.row()); i != -1 && i < k;) {
        const int next = ancestor[i];
        ancestor[i] = k;
        if (next == -1) parent[i] = k;
        i = next;
      }
    }

  // Up-looking LDLᵀ, row by row, dropping redundant rows (header).
  std::vector<std::vector<std::pair<int, double>>> L(n);  // column i: (row k > i, L_ki)
  std::vector<double> D(n, 1.0), Y(n, 0.0);
  std::vector<int> flag(n, -1), pattern(n), pushed;
  std::vector<char> dropped(n, 0);
  for (int k = 0; k < n; ++k) {
    flag[k] = k;
    int top = n;
    double gkk = 0.0;
    for (Eigen::SparseMatrix<double>::InnerIterator it(G, k); it; ++it) {
      int i = static_cast<int>(it.row());
      if (i == k) gkk = it.value();
      if (i > k || (i < k && dropped[i])) continue;
      Y[i] += it.value();
      int len = 0;
      for (; flag[i] != k; i = parent[i]) {
        pattern[len++] = i;
        flag[i] = k;
      }
      while (len > 0) pattern[--top] = pattern[--len];
    }
    double d = Y[k];
    Y[k] = 0.0;
    pushed.clear();
    for (; top < n; ++top) {
      const int i = pattern[top];
      const double yi = Y[i];
      Y[i] = 0.0;
      if (dropped[i]) continue;
      for (const auto& [row, value] : L[i]) Y[row] -= value * yi;
      const double lki = yi / D[i];
      d -= lki * yi;
      L[i].emplace_back(k, lki);
      pushed.push_back(i);
    }
    if (!(d > tolerance * gkk)) {  // also a zero row (gkk = 0) and a NaN
      dropped[k] = 1;
      for (int i : pushed) L[i].pop_back();
      out.redundant.push_back(k);
    } else {
      D[k] = d;
      ++out.rank;
    }
  }
  return out;
}

}  // namespace loopsim
