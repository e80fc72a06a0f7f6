#include "ukfpano/filter/estimator.hpp"

#include <cmath>

#include "ukfpano/filter/orientation_filter.hpp"
#include "ukfpano/filter/smoother.hpp"

namespace ukfpano {
namespace {

void record(FilterResult& out, const OrientationEstimate& e) {
  out.t.push_back(e.t);
  out.q_world_body.push_back(e.q_world_body);
  out.gyro_bias_rad_s.push_back(e.gyro_bias_rad_s);
  out.attitude_covariance.push_back(e.attitude_covariance);
}

}  // namespace

const char* modeName(FilterMode mode) { return mode == FilterMode::kUkf ? "ukf" : "predict"; }

const char* smoothingName(Smoothing smoothing) {
  return smoothing == Smoothing::kRts ? "rts" : "off";
}

Quat attitudeFromGravity(const Vec3& accel_g) {
  if (accel_g.norm() < 1e-9) return Quat::Identity();
  const Vec3 up = accel_g.normalized();  // world +z seen in the body frame
  const double roll = std::atan2(up.y(), up.z());
  const double pitch = std::atan2(-up.x(), std::hypot(up.y(), up.z()));
  return fromRollPitchYaw(roll, pitch, 0.0);
}

FilterResult runFilter(const PreparedImu& imu, const FilterParams& params, FilterMode mode,
                       Smoothing smoothing) {
  FilterResult out;
  const ImuLog& s = imu.samples;
  const std::size_t n = s.size();
  if (n == 0) return out;
  out.t.reserve(n);
  out.q_world_body.reserve(n);
  out.gyro_bias_rad_s.reserve(n);
  out.attitude_covariance.reserve(n);
  Vec3 accel0 = s[0].accel_g;
  if (imu.static_interval) {
    accel0.setZero();
    for (std::size_t k = 0; k < imu.static_interval->count; ++k) accel0 += s[k].accel_g;
  }
  const Quat q0 = attitudeFromGravity(accel0);
  auto fault = [&](std::size_t k) -> std::uint8_t {
    return imu.fault_mask.empty() ? 0 : imu.fault_mask[k];
  };
  auto counters = [&](const OrientationFilter& f) {
    out.updates = f.updates();
    out.rejected_updates = f.rejected();
    out.numerical_resets = f.resets();
  };
  if (smoothing == Smoothing::kRts && mode == FilterMode::kUkf) {
    OrientationSmoother smoother(params);
    smoother.reserve(n);
    smoother.initialize(s[0].t, q0);
    for (std::size_t k = 1; k < n; ++k)
      smoother.update(s[k].t, s[k].gyro_rad_s, s[k].accel_g, fault(k));
    for (const OrientationEstimate& e : smoother.smooth()) record(out, e);
    counters(smoother.filter());
    out.smoothing = Smoothing::kRts;
    return out;
  }
  OrientationFilter filter(params, mode);
  filter.initialize(s[0].t, q0);
  record(out, filter.estimate());
  for (std::size_t k = 1; k < n; ++k)
    record(out, filter.update(s[k].t, s[k].gyro_rad_s, s[k].accel_g, fault(k)));
  counters(filter);
  return out;
}

RotationLog FilterResult::asRotationLog() const {
  return {t, q_world_body, std::vector<bool>(t.size(), true)};
}

}  // namespace ukfpano
