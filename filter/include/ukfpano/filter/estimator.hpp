#pragma once
/// Runs the quaternion UKF (or gyro-only prediction through the same process model) over a
/// calibrated recording, with the adaptive measurement noise and the fault handling.
#include <string>

#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano {

enum class FilterMode { kUkf, kPredict };
const char* modeName(FilterMode mode);

/// Noise parameters. Densities are per sqrt(s), so that Q and R do not depend on the rate.
struct FilterParams {
  bool bias_state = true;     ///< 6-D error state with gyro bias, else 3-D
  double gyro_noise = 0.02;   ///< rad/s/sqrt(Hz): Q_rot = gyro_noise^2 dt
  double bias_walk = 1e-4;    ///< rad/s^2/sqrt(Hz): Q_bias = bias_walk^2 dt
  double accel_noise = 0.03;  ///< g, 1 sigma per axis of the unit gravity direction
  /// Adaptive R, "confidence factor" 1/alpha (docs/filter.md):
  ///   alpha = 1 + ((| |a| - 1 g |) / magnitude_tolerance)^2, then, if the innovation's
  ///   normalised squared norm d2 = nu^T (Pzz + alpha R)^-1 nu exceeds nis_gate,
  ///   alpha *= d2 / nis_gate, so an improbable measurement pulls the state by at most what a
  ///   gate-level innovation would.
  double magnitude_tolerance = 0.05;  ///< g
  double nis_gate = 16.0;             ///< chi^2(3) at p ~ 0.001
  double min_accel_g = 0.3;           ///< below this (free fall) no update at all
  /// Process noise (rad/s/sqrt(Hz)) replacing the gyro on a stuck gyro channel: the axis is
  /// propagated with zero rate and this much uncertainty instead of a bogus rate.
  double fault_rate_noise = 1.0;
  double initial_attitude_sigma = 0.05;  ///< rad
  double initial_bias_sigma = 0.01;      ///< rad/s
};

/// The shipped parameters, tuned on ESE650 sets 1-9 (data/filter_params.json, compiled in).
FilterParams tunedFilterParams();

struct FilterResult {
  std::vector<double> t;
  std::vector<Quat> q_world_body;
  std::vector<Vec3> gyro_bias_rad_s;
  std::vector<Mat3> attitude_covariance;  ///< rotation block of P, rad^2, body frame
  std::size_t updates = 0;
  std::size_t rejected_updates = 0;  ///< skipped: free fall or faulty accelerometer
  std::size_t numerical_resets = 0;  ///< Cholesky/mean failures recovered by re-initialising P
  RotationLog asRotationLog() const;
};

/// Initial attitude from the mean accelerometer reading (roll and pitch; yaw 0, since gravity
/// says nothing about heading).
Quat attitudeFromGravity(const Vec3& accel_g);

/// Filters one recording. The initial attitude is from gravity over the static interval when
/// there is one, else from the first sample.
FilterResult runFilter(const PreparedImu& imu, const FilterParams& params, FilterMode mode);

}  // namespace ukfpano
