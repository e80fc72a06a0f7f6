#include "ukfpano/align/detail/rotation_ransac.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <random>

namespace ukfpano::align::detail {
namespace {

/// Two rays closer than this (rad) do not fix a rotation.
constexpr double kMinHypothesisSeparationRad = 0.01;
/// Stop once a better hypothesis is this unlikely to exist (the usual adaptive bound, Hartley &
/// Zisserman, "Multiple View Geometry", 2nd ed., sec. 4.7.1: N = log(1 - p) / log(1 - w^2)).
constexpr double kConfidence = 0.9999;
constexpr int kMinHypotheses = 20;

std::vector<int> inliersOf(const Eigen::Matrix3d& R, const Rays& a, const Rays& b,
                           double threshold_rad) {
  std::vector<int> in;
  const double t2 = threshold_rad * threshold_rad;
  for (std::size_t k = 0; k < a.size(); ++k)
    if ((R * a[k] - b[k]).squaredNorm() < t2) in.push_back(int(k));
  return in;
}

}  // namespace

std::optional<Eigen::Matrix3d> fitRotation(const Rays& a, const Rays& b,
                                           const std::vector<int>& use) {
  if (use.size() < 2) return std::nullopt;
  // Kabsch: R = V diag(1, 1, det) U^T from the SVD of H = sum a b^T. Two rays alone leave the
  // third singular value at zero, so their cross product joins them (it rotates the same way).
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int k : use) H += a[std::size_t(k)] * b[std::size_t(k)].transpose();
  if (use.size() == 2) {
    const Eigen::Vector3d ca = a[std::size_t(use[0])].cross(a[std::size_t(use[1])]);
    const Eigen::Vector3d cb = b[std::size_t(use[0])].cross(b[std::size_t(use[1])]);
    if (ca.norm() < kMinHypothesisSeparationRad || cb.norm() < kMinHypothesisSeparationRad)
      return std::nullopt;
    H += ca.normalized() * cb.normalized().transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (svd.singularValues()(1) < 1e-9) return std::nullopt;
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (V * U.transpose()).determinant() < 0 ? -1.0 : 1.0;
  return V * D * U.transpose();
}

std::optional<RotationFit> fitRotationRansac(const Rays& a, const Rays& b, double threshold_rad,
                                             int hypotheses, std::uint32_t seed) {
  const int n = int(a.size());
  if (n < 2) return std::nullopt;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  RotationFit best;
  int needed = hypotheses;
  for (int h = 0; h < std::min(hypotheses, std::max(needed, kMinHypotheses)); ++h) {
    const int i = pick(rng);
    int j = pick(rng);
    if (i == j) j = (j + 1) % n;
    const auto R = fitRotation(a, b, {i, j});
    if (!R) continue;
    std::vector<int> in = inliersOf(*R, a, b, threshold_rad);
    if (in.size() <= best.inliers.size()) continue;
    best = {*R, std::move(in)};
    const double w = double(best.inliers.size()) / double(n);
    needed = w >= 1.0 ? 0 : int(std::ceil(std::log(1.0 - kConfidence) / std::log(1.0 - w * w)));
  }
  if (best.inliers.size() < 2) return std::nullopt;
  // Refit on the inliers twice: the second count uses the better rotation.
  for (int pass = 0; pass < 2; ++pass) {
    const auto R = fitRotation(a, b, best.inliers);
    if (!R) break;
    std::vector<int> in = inliersOf(*R, a, b, threshold_rad);
    if (in.size() < best.inliers.size()) break;
    best = {*R, std::move(in)};
  }
  return best;
}

}  // namespace ukfpano::align::detail
