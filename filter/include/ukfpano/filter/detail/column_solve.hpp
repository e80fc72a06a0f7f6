#pragma once
/// Solves with a matrix right-hand side one column at a time. For the filter's fixed 3x3 and
/// 6x6 systems Eigen sends a matrix right-hand side through its blocked triangular solver (the
/// path sized for large matrices: packing, a GEMM kernel), which took about a fifth of the
/// smoothed 6-D filter's instructions; a vector right-hand side takes its unrolled
/// substitution. The same arithmetic per column, so the same result.
#include <Eigen/Core>

namespace ukfpano::detail {

/// solver.solve(B), column by column; `solver` is any Eigen decomposition or triangular view
/// with solve(vector).
template <class Solver, class Rhs>
typename Rhs::PlainObject solveByColumns(const Solver& solver, const Rhs& B) {
  typename Rhs::PlainObject X(B.rows(), B.cols());
  for (Eigen::Index j = 0; j < B.cols(); ++j) X.col(j) = solver.solve(B.col(j));
  return X;
}

}  // namespace ukfpano::detail
