// Cholesky factorisation of small fixed-size symmetric matrices, written out for speed: Eigen's
// LLT goes through its general-size kernels even for a 9x9 matrix, which costs several times
// more than these few hundred flops (the marker filter factors a 9x9 every frame per marker).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace skel::predict::internal {

// Lower-triangular L with L L^T = A (only A's lower triangle is read); the strict upper
// triangle of L is set to zero. Returns false when a pivot is not a positive finite number,
// i.e. when A is not numerically positive definite or holds NaN (a NaN anywhere in the lower
// triangle reaches a later pivot).
//
// Right-looking (outer-product) order: after each column the trailing submatrix is updated by
// independent, vectorisable multiply-adds, so the dependency chain per column is one square
// root and one division (issued together) instead of a dot product followed by both.
template <int N>
bool CholeskyLower(const Eigen::Matrix<double, N, N>& A, Eigen::Matrix<double, N, N>* L_out) {
  Eigen::Matrix<double, N, N>& a = *L_out;
  a = A;
#pragma GCC unroll 16
  for (int j = 0; j < N; ++j) {
    const double pivot = a(j, j);
    if (!(pivot > 0.0) || !std::isfinite(pivot)) return false;
    const double l_jj = std::sqrt(pivot);
    const double inverse_pivot = 1.0 / pivot;
    const double scale = l_jj * inverse_pivot;  // 1 / l_jj
    a(j, j) = l_jj;
#pragma GCC unroll 16
    for (int i = j + 1; i < N; ++i) a(i, j) *= scale;
#pragma GCC unroll 16
    for (int k = j + 1; k < N; ++k) {
      const double a_kj = a(k, j);
#pragma GCC unroll 16
      for (int i = k; i < N; ++i) a(i, k) -= a(i, j) * a_kj;
    }
  }
  a.template triangularView<Eigen::StrictlyUpper>().setZero();
  return true;
}

// The same for a matrix whose size n is known at run time only (storage with a fixed maximum,
// e.g. a stacked measurement's S): factors the leading n x n block of *a in place into its
// lower triangle (the strict upper triangle is left as it was).
template <typename Matrix>
bool CholeskyLowerInPlace(Matrix* a_out, int n) {
  Matrix& a = *a_out;
  for (int j = 0; j < n; ++j) {
    const double pivot = a(j, j);
    if (!(pivot > 0.0) || !std::isfinite(pivot)) return false;
    const double l_jj = std::sqrt(pivot);
    const double scale = l_jj / pivot;
    a(j, j) = l_jj;
    for (int i = j + 1; i < n; ++i) a(i, j) *= scale;
    for (int k = j + 1; k < n; ++k) {
      const double a_kj = a(k, j);
      for (int i = k; i < n; ++i) a(i, k) -= a(i, j) * a_kj;
    }
  }
  return true;
}

// B <- (L L^T)^-1 B for the n x n lower factor L from CholeskyLowerInPlace and the first n rows
// of B (any number of columns): a forward and a back substitution per column.
template <typename Factor, typename Rhs>
void CholeskySolveInPlace(const Factor& L, int n, Rhs* b_out) {
  Rhs& b = *b_out;
  for (int c = 0; c < b.cols(); ++c) {
    for (int i = 0; i < n; ++i) {
      double sum = b(i, c);
      for (int k = 0; k < i; ++k) sum -= L(i, k) * b(k, c);
      b(i, c) = sum / L(i, i);
    }
    for (int i = n - 1; i >= 0; --i) {
      double sum = b(i, c);
      for (int k = i + 1; k < n; ++k) sum -= L(k, i) * b(k, c);
      b(i, c) = sum / L(i, i);
    }
  }
}

}  // namespace skel::predict::internal
