#pragma once
/// Rotation-only two-view geometry: the rotation R with b = R a for unit rays a (camera i)
/// and b (camera j) of the same world points, as for a camera that only turns.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

namespace ukfpano::align::detail {

using Rays = std::vector<Eigen::Vector3d>;

/// Least-squares rotation (Kabsch) taking a[k] onto b[k] over `use`; nullopt when the rays are
/// degenerate (fewer than two distinct directions).
std::optional<Eigen::Matrix3d> fitRotation(const Rays& a, const Rays& b,
                                           const std::vector<int>& use);

struct RotationFit {
  Eigen::Matrix3d R_j_i = Eigen::Matrix3d::Identity();
  std::vector<int> inliers;  ///< indices into the rays, ascending
};

/// RANSAC over two-point hypotheses, then a refit on the inliers and a recount. A ray pair is
/// an inlier when |R a - b| < threshold_rad (the chord, ~ the angle). Seeded: deterministic.
std::optional<RotationFit> fitRotationRansac(const Rays& a, const Rays& b, double threshold_rad,
                                             int hypotheses, std::uint32_t seed);

}  // namespace ukfpano::align::detail
