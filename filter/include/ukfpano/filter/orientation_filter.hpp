#pragma once
/// Streaming orientation: one calibrated IMU sample in, the current orientation and its
/// covariance out. The quaternion UKF (ukf.hpp) with the gyro as control input, gravity as the
/// measurement, the adaptive measurement noise and the stuck-channel handling of FilterParams.
/// runFilter() (estimator.hpp) is this class run over a recording.
///
///   ukfpano::OrientationFilter filter(params);            // FilterParams, e.g. tuned ones
///   for (const auto& s : samples) {                       // t in s, gyro rad/s, accel in g
///     const ukfpano::OrientationEstimate e = filter.update(s.t, s.gyro_rad_s, s.accel_g);
///     use(e.q_world_body, e.attitude_covariance);
///   }
#include <cstdint>
#include <memory>

#include "ukfpano/filter/estimator.hpp"

namespace ukfpano {
namespace detail {
struct ForwardPass;
}
class OrientationSmoother;

/// What update() did with a sample.
enum class StepKind {
  kInitialised,  ///< first sample: attitude from its accelerometer reading (no yaw)
  kUpdated,      ///< predicted with the gyro, corrected with the accelerometer
  kPredicted,    ///< gyro only: predict mode, free fall or a faulty accelerometer
  kReset,        ///< numerical failure; covariance re-initialised (the attitude is kept)
  kSkipped,      ///< input rejected (non-finite value or time going backwards): no change
};
const char* stepName(StepKind kind);

struct OrientationEstimate {
  double t = 0.0;  ///< s, the time of the last accepted sample
  Quat q_world_body = Quat::Identity();
  Vec3 gyro_bias_rad_s = Vec3::Zero();      ///< zero unless FilterParams::bias_state
  Mat3 attitude_covariance = Mat3::Zero();  ///< rad^2, body-frame rotation vector
  StepKind step = StepKind::kSkipped;
};

class OrientationFilter {
 public:
  explicit OrientationFilter(const FilterParams& params = {}, FilterMode mode = FilterMode::kUkf);
  ~OrientationFilter();
  OrientationFilter(OrientationFilter&&) noexcept;
  OrientationFilter& operator=(OrientationFilter&&) noexcept;

  /// Starts from a known attitude at time t instead of the first sample's gravity direction.
  void initialize(double t, const Quat& q_world_body);

  /// One sample at time t (s, increasing; equal times are allowed and predict over dt = 0):
  /// gyro in rad/s and specific force in g, both in the body frame, each the value at t (the
  /// prediction from the previous sample integrates the mean of the two gyro samples, the
  /// trapezoid rule; docs/filter.md#filter). `faults` marks unusable
  /// channels (bit c: Channel c, as in ChannelFaultMask): a stuck gyro axis is propagated at
  /// zero true rate with FilterParams::fault_rate_noise, a faulty accelerometer skips the
  /// correction.
  OrientationEstimate update(double t, const Vec3& gyro_rad_s, const Vec3& accel_g,
                             std::uint8_t faults = 0);

  bool initialized() const;
  const OrientationEstimate& estimate() const;
  std::size_t updates() const;   ///< accelerometer corrections applied
  std::size_t rejected() const;  ///< corrections skipped (free fall, faulty accelerometer)
  std::size_t resets() const;    ///< numerical failures recovered
  std::size_t skipped() const;   ///< samples refused by update()

 private:
  friend class OrientationSmoother;
  /// Appends one record per initialize()/update() call to `pass` (null: none, the default).
  void recordForwardPass(detail::ForwardPass* pass);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ukfpano
