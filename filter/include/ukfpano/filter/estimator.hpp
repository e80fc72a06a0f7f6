#pragma once
/// Runs the quaternion UKF (or gyro-only prediction through the same process model) over a
/// calibrated recording, with the adaptive measurement noise and the fault handling.
#include <string>

#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/filter_params.hpp"
#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano {

enum class FilterMode { kUkf, kPredict };
const char* modeName(FilterMode mode);

/// Whether a whole recording is smoothed after filtering (smoother.hpp): kRts, the unscented
/// RTS smoother, uses every sample for every estimate; kOff keeps the causal filter's output.
/// Gyro-only prediction (FilterMode::kPredict) has no measurement to smooth with and ignores it.
enum class Smoothing { kOff, kRts };
const char* smoothingName(Smoothing smoothing);

struct FilterResult {
  std::vector<double> t;
  std::vector<Quat> q_world_body;
  std::vector<Vec3> gyro_bias_rad_s;
  std::vector<Mat3> attitude_covariance;  ///< rotation block of P, rad^2, body frame
  Smoothing smoothing = Smoothing::kOff;  ///< what produced the estimates
  std::size_t updates = 0;
  std::size_t rejected_updates = 0;  ///< skipped: free fall or faulty accelerometer
  std::size_t numerical_resets = 0;  ///< Cholesky/mean failures recovered by re-initialising P
  RotationLog asRotationLog() const;
};

/// Initial attitude from the mean accelerometer reading (roll and pitch; yaw 0, since gravity
/// says nothing about heading).
Quat attitudeFromGravity(const Vec3& accel_g);

/// Filters one recording, and with Smoothing::kRts smooths it (OrientationSmoother; memory
/// linear in the samples, OrientationSmoother::bytesPerSample). The initial attitude is from
/// gravity over the static interval when there is one, else from the first sample.
FilterResult runFilter(const PreparedImu& imu, const FilterParams& params, FilterMode mode,
                       Smoothing smoothing = Smoothing::kOff);

}  // namespace ukfpano
