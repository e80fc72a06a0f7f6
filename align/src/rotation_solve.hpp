#pragma once
/// The joint solve of registration: world-frame tangent corrections d_k of every frame's
/// rotation, R_world_cam_k = Exp(d_k) R0_k, by robust nonlinear least squares (Ceres).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "lens_math.hpp"
#include "ukfpano/align/detail/ray_residuals.hpp"
#include "ukfpano/core/result.hpp"

namespace ukfpano::align::detail {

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
  /// Self-calibration: the focal length and k1 of this lens are solved for with the
  /// corrections, starting here (cx, cy and the family stay), the rays unprojected from the
  /// matches' pixels and turned by R0 (one per frame); focal_px stays the chord-to-pixel scale.
  std::optional<LensIntrinsics> lens;
  bool hold_lens = false;  ///< the lens as given, not solved for (no covariance)
  std::vector<Eigen::Matrix3d> R0;
};

struct SolveOutput {
  std::vector<Eigen::Vector3d> d;  ///< rotation-vector corrections, rad, world frame
  double rms_px_before = 0, rms_px_after = 0;
  int iterations = 0;
  bool converged = false;
  std::optional<LensIntrinsics> lens;  ///< self-calibration: the solved lens
};

/// The ray residual of match m (pixels, unweighted: |f (Exp(d_i) u - Exp(d_j) v)| with the
/// solution's rays when self-calibrating).
double residualPx(const SolveInput& in, const SolveOutput& out, const RayMatch& m);

/// The corrections, or why the solver gave none.
Result<SolveOutput> solveCorrections(const SolveInput& in);

/// Self-calibration: the covariance of (focal_px, k1) at the solution `out` of `in`, the
/// pixel residuals weighted by their own scatter (RMS per component) and the priors by their
/// sigmas; nullopt when Ceres finds the problem rank-deficient. Contract: in.lens, out.lens.
std::optional<Eigen::Matrix2d> lensCovariance(const SolveInput& in, const SolveOutput& out);

}  // namespace ukfpano::align::detail
