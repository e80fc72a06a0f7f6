#pragma once
/// Fixed-interval smoothing of a whole recording: the unscented Rauch-Tung-Striebel smoother
/// (Saerkkae 2008, "Unscented Rauch-Tung-Striebel Smoother", IEEE TAC 53(3), eqs. 9-17) on the
/// tangent-space models of OrientationFilter (3-D rotation or 6-D rotation + gyro bias state).
///
/// The forward pass is OrientationFilter itself (same predictions, corrections, adaptive R and
/// fault handling); it keeps, per sample, the predicted and filtered means and covariances and
/// the cross-covariance of each prediction. The backward pass combines them in the tangent
/// space, never by adding quaternions:
///   G_k = C_k+1 P_k+1|k^-1,          delta = x^s_k+1 [-] x_k+1|k,
///   x^s_k = x_k|k [+] G_k delta,     P^s_k = P_k|k + G_k (P^s_k+1 - P_k+1|k) G_k^T,
/// with P^s_k+1 moved into the tangent space at x_k+1|k by Jr^-1(delta) and P^s_k into the one
/// at x^s_k by Jr(G_k delta) (right Jacobians, Sola et al. 2018, eqs. 143-146).
///
///   ukfpano::OrientationSmoother smoother(params);
///   for (const auto& s : samples) smoother.update(s.t, s.gyro_rad_s, s.accel_g);
///   const std::vector<ukfpano::OrientationEstimate> smoothed = smoother.smooth();
///
/// Memory is linear in the samples: bytesPerSample() (about 0.3 KB with the 3-D state, 1 KB
/// with the 6-D one) until the smoother is destroyed, plus the returned estimates.
#include <memory>
#include <vector>

#include "ukfpano/filter/orientation_filter.hpp"

namespace ukfpano {

class OrientationSmoother {
 public:
  explicit OrientationSmoother(const FilterParams& params = {});
  ~OrientationSmoother();
  OrientationSmoother(OrientationSmoother&&) noexcept;
  OrientationSmoother& operator=(OrientationSmoother&&) noexcept;

  /// As OrientationFilter::initialize; adds one sample to the record.
  void initialize(double t, const Quat& q_world_body);

  /// As OrientationFilter::update: returns the causal (filtered) estimate and records the
  /// sample for smooth().
  OrientationEstimate update(double t, const Vec3& gyro_rad_s, const Vec3& accel_g,
                             std::uint8_t faults = 0);

  /// The forward filter (its counters: updates(), rejected(), resets(), skipped()).
  const OrientationFilter& filter() const;

  /// Reserves the record for this many initialize()/update() calls (a whole recording: saves
  /// the reallocations of a growing record).
  void reserve(std::size_t samples);

  /// initialize() and update() calls recorded so far.
  std::size_t size() const;

  /// The backward pass over everything recorded: one estimate per initialize()/update() call,
  /// in order, with the call's t and step kind and the smoothed attitude, gyro bias and
  /// attitude covariance (rad^2, body-frame rotation vector). The last sample's is the
  /// filtered one; a sample refused by update() repeats the smoothed value of the one before it.
  /// Where a numerical reset broke the filter's chain the backward pass restarts from the
  /// filtered belief.
  std::vector<OrientationEstimate> smooth() const;

  /// What the record holds per sample (bytes), for the state size of `params`.
  static std::size_t bytesPerSample(const FilterParams& params);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ukfpano
