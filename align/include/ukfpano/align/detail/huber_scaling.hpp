#pragma once
/// A Huber loss folded into one item's residuals, for a residual block that holds many items
/// (a pair's samples or matches) each robust on its own; Ceres's loss functions act on a
/// whole block.
#include <cmath>

namespace ukfpano::align::detail {

/// For an item's residuals r with x = |r|^2: r -> s(x) r, s = sqrt(k rho(x) / x), with Huber's
/// rho at `huber` (rho(x) = x up to huber^2, 2 huber sqrt(x) - huber^2 beyond). The squares of
/// s r sum to k rho(x), the cost of a ceres::ScaledLoss(HuberLoss(huber), k) on a block of
/// the item alone; s and ds/dx give s r's exact Jacobian.
struct HuberScaling {
  double s = 1.0, ds = 0.0;

  HuberScaling(double x, double huber, double k = 1.0) : s(std::sqrt(k)) {
    if (x <= huber * huber) return;
    const double norm = std::sqrt(x), rho = 2.0 * huber * norm - huber * huber;
    s = std::sqrt(k * rho / x);
    // d(s^2)/dx = k (rho' x - rho) / x^2 with rho' = huber / norm.
    ds = k * (huber / norm * x - rho) / (2.0 * s * x * x);
  }

  /// J (N rows of `cols`, row-major), the Jacobian of the unscaled r, becomes that of s r:
  /// s J + 2 ds r (r^T J). Before scaling r.
  template <int N>
  void scaleJacobian(const double* r, double* J, int cols) const {
    for (int q = 0; q < cols; ++q) {
      double rJ = 0;
      for (int c = 0; c < N; ++c) rJ += r[c] * J[c * cols + q];
      for (int c = 0; c < N; ++c) J[c * cols + q] = s * J[c * cols + q] + 2.0 * ds * r[c] * rJ;
    }
  }

  template <int N>
  void scaleResiduals(double* r) const {
    for (int c = 0; c < N; ++c) r[c] *= s;
  }
};

}  // namespace ukfpano::align::detail
