#pragma once
/// The joint solve of registration: world-frame tangent corrections d_k of every frame's
/// rotation, R_world_cam_k = Exp(d_k) R0_k, by robust nonlinear least squares (Ceres).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "ukfpano/core/result.hpp"

namespace ukfpano::align::detail {

/// One verified match: the rays of frames i and j, already turned into the world by the
/// prior rotations (u = R0_i a, v = R0_j b), so the residual is w f (Exp(d_i) u - Exp(d_j) v).
struct RayMatch {
  std::uint32_t i = 0, j = 0;
  Eigen::Vector3d u, v;
  double weight = 1;  ///< 1 / the keypoints' localisation scale
};

/// Keep the prior's relative rotation of frames i and j: residual Log(Exp(-d_i) Exp(d_j)) /
/// sigma_rad, robust at huber_sigmas.
struct RelativePrior {
  std::uint32_t i = 0, j = 0;
  double sigma_rad = 0;
};

struct SolveInput {
  std::size_t frames = 0;
  std::vector<RayMatch> matches;
  std::vector<RelativePrior> relative;
  double focal_px = 0;  ///< turns ray chords into pixels
  double ray_huber_px = 1;
  double relative_huber_sigmas = 3;
  double absolute_sigma_rad = 0;  ///< residual d_k / sigma on every frame (the gauge)
  int max_iterations = 50;
  unsigned threads = 1;
};

struct SolveOutput {
  std::vector<Eigen::Vector3d> d;  ///< rotation-vector corrections, rad, world frame
  double rms_px_before = 0, rms_px_after = 0;
  int iterations = 0;
  bool converged = false;
};

/// The corrections, or why the solver gave none.
Result<SolveOutput> solveCorrections(const SolveInput& in);

}  // namespace ukfpano::align::detail
