#pragma once
/// The ray residuals of registration's joint solve (docs/registration.md, step 6) and their
/// derivatives, apart from the solver that minimises them.
#include <Eigen/Core>
#include <cstdint>
#include <span>

namespace ukfpano::align::detail {

/// One verified match: the rays of frames i and j, already turned into the world by the
/// prior rotations (u = R0_i a, v = R0_j b), so the residual is w f (Exp(d_i) u - Exp(d_j) v).
struct RayMatch {
  std::uint32_t i = 0, j = 0;
  Eigen::Vector3d u, v;
  double weight = 1;  ///< 1 / the keypoints' localisation scale
  /// The keypoints (pixels) of the two rays: self-calibration unprojects them with the lens
  /// being solved for, u = R0_i ray(px_i), v = R0_j ray(px_j).
  Eigen::Vector2d px_i = Eigen::Vector2d::Zero(), px_j = Eigen::Vector2d::Zero();
};

/// The residuals of a pair's matches (every one between frames matches.front().i and .j),
/// 3 a match: w f (Exp(d_i) u - Exp(d_j) v), f = focal_px, d the frames' world-frame rotation
/// vectors; each match Huber-robust on its own at huber_px (HuberScaling: the cost of a
/// ceres::HuberLoss on a block per match). When `jacobians` is given, their derivatives in
/// d_i (jacobians[0]) and d_j (jacobians[1]) where not null, row-major, 3 columns:
/// -w f [Exp(d_i) u]x Jl(d_i) and w f [Exp(d_j) v]x Jl(d_j), before the Huber scaling, with
/// Jl the left Jacobian of SO(3), Exp(d + e) ~ Exp(Jl(d) e) Exp(d) (Sola et al. 2018, eqs.
/// 143-146; Jl(d) = Jr(d)^T).
void pairRayResiduals(std::span<const RayMatch> matches, const double* d_i, const double* d_j,
                      double focal_px, double huber_px, double* residuals,
                      double* const* jacobians);

}  // namespace ukfpano::align::detail
