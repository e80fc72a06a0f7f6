// Relative rotations of frame pairs from the images alone (no prior): features matched near
// the same pixel, then the two-point rotation RANSAC (docs/alignment.md).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>

#include "features.hpp"
#include "ukfpano/align/detail/rotation_ransac.hpp"
#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/align/imu_to_camera.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"

namespace ukfpano::align {
namespace {

constexpr int kRansacHypotheses = 300;
constexpr double kRatio = 0.8;  ///< Lowe's ratio test, as registration uses
/// The weight of a pair's least-fixed direction (the roll) is kept at least this fraction of
/// the best-fixed one's: the weight models feature noise only, not the lens model's error,
/// which on karma's fisheye read as a pinhole tilted camera z by 9 deg with no floor (1.1 deg
/// with this one; synthesised pinhole frames: 0.045 deg against 0.043 with none, 0.10 with
/// equal weights).
constexpr double kMinDirectionWeight = 0.1;

std::size_t pairStep(const std::vector<double>& ts, double pair_dt_s) {
  std::vector<double> dt;
  for (std::size_t k = 1; k < ts.size(); ++k) dt.push_back(ts[k] - ts[k - 1]);
  if (dt.empty()) return 1;
  std::nth_element(dt.begin(), dt.begin() + std::ptrdiff_t(dt.size() / 2), dt.end());
  const double median = dt[dt.size() / 2];
  return median > 0 ? std::max<std::size_t>(1, std::size_t(std::lround(pair_dt_s / median))) : 1;
}

detail::Rays raysOf(const render::CameraModel& camera, const detail::FrameFeatures& f,
                    const std::vector<std::pair<int, int>>& matches, bool first) {
  detail::Rays rays;
  for (const auto& m : matches) {
    const cv::Point2f p = f.px[std::size_t(first ? m.first : m.second)];
    const glm::vec3 r = render::cameraRay(camera, p.x, p.y);
    rays.emplace_back(double(r.x), double(r.y), double(r.z));
  }
  return rays;
}

}  // namespace

std::vector<ImageRotation> measureImageRotations(const FrameStack& frames,
                                                 const render::CameraModel& camera,
                                                 const ImageRotationOptions& o) {
  return measureImageRotations(
      digestFrames(frames, {.time_offset_levels = false,
                            .features = {featureSettings(RegistrationOptions{})},
                            .threads = o.threads}),
      camera, o);
}

std::vector<ImageRotation> measureImageRotations(const FrameDigest& frames,
                                                 const render::CameraModel& camera,
                                                 const ImageRotationOptions& o) {
  const std::size_t n = frames.count();
  const std::size_t step = pairStep(frames.ts, o.pair_dt_s);
  if (n <= step) return {};
  const RegistrationOptions detect;  // registration's detector settings
  const auto* detected = frames.featuresFor(featureSettings(detect));
  UKFPANO_ENSURE(detected != nullptr);
  std::vector<detail::FrameFeatures> features(n);
  parallelFor(n, o.threads, [&](std::size_t k) {
    features[k] = detail::finishFeatures(*(*detected)[k], detect);
  });
  const double f_px = 0.5 * double(camera.fx + camera.fy);
  const float radius_px = float(f_px * o.max_angle_deg * 3.14159265358979323846 / 180.0);
  std::vector<std::optional<ImageRotation>> out(n - step);
  parallelFor(n - step, o.threads, [&](std::size_t i) {
    const detail::FrameFeatures& a = features[i];
    const detail::FrameFeatures& b = features[i + step];
    std::vector<std::optional<cv::Point2f>> same(a.px.begin(), a.px.end());
    const auto matches = detail::matchFeatures(a, b, same, radius_px, kRatio);
    if (int(matches.size()) < o.min_inliers) return;
    const detail::Rays rays_j = raysOf(camera, b, matches, false);
    const auto fit =
        detail::fitRotationRansac(raysOf(camera, a, matches, true), rays_j, o.threshold_px / f_px,
                                  kRansacHypotheses, std::uint32_t(i + 1));
    if (!fit || int(fit->inliers.size()) < o.min_inliers ||
        double(fit->inliers.size()) < o.min_inlier_ratio * double(matches.size()))
      return;
    // A turn d moves ray b by d x b: |d x b|^2 = d^T (I - b b^T) d.
    Mat3 W = Mat3::Zero();
    for (int k : fit->inliers) {
      const Vec3& r = rays_j[std::size_t(k)];
      W += Mat3::Identity() - r * r.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(W);
    const Vec3 lambda = eig.eigenvalues() / eig.eigenvalues().maxCoeff();
    W = eig.eigenvectors() * lambda.cwiseMax(kMinDirectionWeight).asDiagonal() *
        eig.eigenvectors().transpose();
    out[i] = ImageRotation{
        .i = i, .j = i + step, .R_j_i = fit->R_j_i, .inliers = fit->inliers.size(), .weight = W};
  });
  std::vector<ImageRotation> rotations;
  for (auto& r : out)
    if (r) rotations.push_back(*r);
  return rotations;
}

}  // namespace ukfpano::align
