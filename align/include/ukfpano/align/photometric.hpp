#pragma once
/// Exposure gains and lens vignetting from the frames' overlaps (docs/rendering.md#exposure-
/// and-vignetting): the photometric model of render/photometric.hpp, estimated from the
/// pairs of frames that the rotations say overlap, as Hugin's photometric optimiser and
/// OpenCV's gain compensators do. Works from a FrameDigest (the frames' small RGB grids,
/// DigestOptions::photometric_grid), so no stage holds the recording's pixels.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ukfpano/align/pair_options.hpp"
#include "ukfpano/core/result.hpp"
#include "ukfpano/render/frame_rotations.hpp"
#include "ukfpano/render/geometry.hpp"
#include "ukfpano/render/photometric.hpp"

namespace ukfpano::align {

struct FrameDigest;

struct PhotometricOptions {
  /// One gain per channel (white balance) instead of one per frame for all three.
  bool per_channel = false;
  /// Estimate the vignetting polynomial (else it stays 1: gains only).
  bool vignetting = true;
  /// Huber scale of the log-ratio residuals: 0.05 = 5 % (parallax, moving water, a block that
  /// straddles an edge and is sampled at a slightly different place in the other frame).
  double huber_log = 0.05;
  /// Prior on each log gain towards 0 (gain 1), 1 / sigma: weak, it holds the frames that
  /// overlap none and fixes the gauge; the solution's mean log gain is then shifted to 0
  /// exactly (the overall exposure is unobservable, like the heading).
  double gain_prior_sigma = 1.0;
  /// Prior on a, b, c towards 0 (no fall-off).
  double vignetting_prior_sigma = 1.0;
  /// Pairs as registration picks them (frame_pairs.hpp).
  PairOptions pairs;
  /// Grid samples used per pair and direction, spread over the overlap; the grid is walked
  /// with a stride that tries about 4 times as many blocks.
  int max_samples_per_pair = 24;
  /// The most samples one solve takes as residuals (each about 0.2 kB with Ceres's share). A
  /// recording with more than max_samples / (2 max_samples_per_pair) pairs (about 1300
  /// frames) is solved in two steps instead: the fall-off from the samples of every k-th pair,
  /// then the gains from each pair's mean log ratio with the fall-off held, so its memory grows
  /// by a residual per pair, not per sample.
  int max_samples = 1 << 19;
  /// Grid values at or below this (levels, 0..255) are too dark for a log ratio.
  float min_level = 8.0f;
  int max_iterations = 50;
  unsigned threads = 0;  ///< 0: one per core
};

struct PhotometricReport {
  std::size_t frames = 0;   ///< with a rotation
  std::size_t linked = 0;   ///< of them, in at least one sampled pair
  std::size_t pairs = 0;    ///< pairs with samples
  std::size_t samples = 0;  ///< grid samples (both directions of every pair)
  /// Pairs the fall-off was fitted on, when a long recording's samples did not fit one solve
  /// (PhotometricOptions::max_samples); 0 when every sample was a residual.
  std::size_t fall_off_pairs = 0;
  double rms_before = 0;  ///< log-ratio RMS at gain 1, no fall-off
  double rms_after = 0;   ///< at the estimate
  int iterations = 0;     ///< Ceres iterations
  double solve_s = 0;     ///< pairs, samples and the solve, in all
  double pairs_s = 0;     ///< of it, choosing the pairs
  double sample_s = 0;  ///< of it, sampling the grids (a long recording: and fitting its fall-off)
};

struct PhotometricEstimate {
  /// Gains for every frame of the digest (1 for frames without a rotation), mean log gain 0
  /// over the frames with one; the shared vignetting.
  render::PhotometricModel model;
  PhotometricReport report;
};

/// The model that makes overlapping frames agree: for a grid sample p of frame i seen at q in
/// frame j (by `frames`' rotations and `camera`), per channel c the residual
/// `(log I_i(p) - log g_i - log V(r_p)) - (log I_j(q) - log g_j - log V(r_q))`, I_j bilinear in
/// j's grid, Huber-robust, over both directions of every pair; plus the weak priors. A channel
/// that either grid has clipped or dark is left out of its sample. `frames` indexes the digest
/// (render::matchFrames of digest.ts). Failure (no exception) when the digest holds no grids,
/// no pair has samples, Ceres fails, or the estimated vignetting reaches zero inside the frame.
Result<PhotometricEstimate> estimatePhotometric(const FrameDigest& digest,
                                                const render::MatchedFrames& frames,
                                                const render::CameraModel& camera,
                                                const PhotometricOptions& options = {});

}  // namespace ukfpano::align
