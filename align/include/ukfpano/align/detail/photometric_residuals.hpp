#pragma once
/// The residuals of the photometric estimate (align/photometric.hpp's model) and their
/// derivatives, apart from the solver that minimises them.
#include <cstdint>
#include <span>

namespace ukfpano::align::detail {

/// One grid sample seen in two frames: the log of each channel in each, and r^2 (half-
/// diagonals^2) at each. A channel that is clipped or dark in either frame is left out on its
/// own (bit c of `channels` clear), so a frame over a dark blue sea, whose red is below
/// `min_level` everywhere, is still linked by its green and blue.
struct PhotometricSample {
  std::uint32_t i = 0, j = 0;  ///< entries of MatchedFrames
  double log_i[3] = {}, log_j[3] = {};
  double s_i = 0, s_j = 0;
  std::uint8_t channels = 0;  ///< bit c: channel c is usable in both frames
};

/// log V(s) = log(1 + a s + b s^2 + c s^3) for v = (a, b, c), s = r^2, and its gradient in v
/// when `grad` is given; false where V <= render::kMinVignetting (the solver rejects the step).
bool logVignetting(const double v[3], double s, double& out, double* grad = nullptr);

/// The three channels' log-ratio residuals of sample s (0 for a channel left out) at the log
/// gains gi of its frame i and gj of its frame j (G = 1: grey gains, 3: per channel), and
/// when `dr_dv` is given the derivative of a kept channel's residual in v, the same for every
/// channel (in gi[g] it is -1, in gj[g] +1). False where logVignetting fails at either end.
template <int G>
bool sampleResiduals(const PhotometricSample& s, const double* gi, const double* gj,
                     const double v[3], double r[3], double* dr_dv = nullptr);

/// The residuals of a pair's samples (both directions; every sample joins the frames of
/// samples.front()), 3 a sample, and when `jacobians` is given their derivatives in the
/// parameter blocks that are not null: params = {log g of samples.front().i (G), log g of
/// its j (G), v (3)}, each Jacobian row-major (3 x samples.size() rows). Each sample is
/// Huber-robust on its own: its residuals r come out as r sqrt(rho(|r|^2) / |r|^2), with
/// rho(x) = x up to huber^2 and 2 huber sqrt(x) - huber^2 beyond, so that their squares sum
/// to rho(|r|^2), the cost of a ceres::HuberLoss(huber) on a block per sample; the Jacobian
/// is that scaling's, exactly. False where sampleResiduals fails for any sample.
template <int G>
bool pairSampleResiduals(std::span<const PhotometricSample> samples, const double* const* params,
                         double huber, double* residuals, double* const* jacobians);

}  // namespace ukfpano::align::detail
