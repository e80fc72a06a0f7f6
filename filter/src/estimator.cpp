#include "ukfpano/filter/estimator.hpp"

#include <cmath>

#include "ukfpano/filter/ukf.hpp"

namespace ukfpano {
namespace {

template <int N>
typename QuaternionUkf<N>::Cov initialCovariance(const FilterParams& p) {
  typename QuaternionUkf<N>::Cov P = QuaternionUkf<N>::Cov::Zero();
  P.template topLeftCorner<3, 3>() =
      Mat3::Identity() * p.initial_attitude_sigma * p.initial_attitude_sigma;
  if constexpr (N == 6)
    P.template bottomRightCorner<3, 3>() =
        Mat3::Identity() * p.initial_bias_sigma * p.initial_bias_sigma;
  return P;
}

/// Adaptive measurement-noise scale alpha (see FilterParams).
double measurementScale(const Vec3& accel_g, const Vec3& innovation, const Mat3& Pzz, const Mat3& R,
                        const FilterParams& p) {
  const double excess = std::abs(accel_g.norm() - 1.0) / p.magnitude_tolerance;
  double alpha = 1.0 + excess * excess;
  const Eigen::LLT<Mat3> llt(Pzz + alpha * R);
  if (llt.info() == Eigen::Success) {
    const double d2 = innovation.dot(llt.solve(innovation));
    if (d2 > p.nis_gate) alpha *= d2 / p.nis_gate;
  }
  return alpha;
}

template <int N>
FilterResult run(const PreparedImu& imu, const FilterParams& p, FilterMode mode) {
  using Ukf = QuaternionUkf<N>;
  FilterResult out;
  const ImuLog& s = imu.samples;
  const std::size_t n = s.size();
  out.t.reserve(n);
  out.q_world_body.reserve(n);
  out.gyro_bias_rad_s.reserve(n);
  out.attitude_covariance.reserve(n);
  if (n == 0) return out;

  Vec3 accel0 = s[0].accel_g;
  if (imu.static_interval) {
    accel0.setZero();
    for (std::size_t k = 0; k < imu.static_interval->count; ++k) accel0 += s[k].accel_g;
  }
  const AttitudeState x0{attitudeFromGravity(accel0), Vec3::Zero()};
  const typename Ukf::Cov P0 = initialCovariance<N>(p);
  Ukf ukf(x0, P0);
  const Mat3 R = Mat3::Identity() * p.accel_noise * p.accel_noise;

  auto record = [&](double t) {
    out.t.push_back(t);
    out.q_world_body.push_back(ukf.state().q_world_body);
    out.gyro_bias_rad_s.push_back(ukf.state().gyro_bias_rad_s);
    out.attitude_covariance.push_back(ukf.covariance().template topLeftCorner<3, 3>());
  };
  record(s[0].t);
  for (std::size_t k = 1; k < n; ++k) {
    const double dt = s[k].t - s[k - 1].t;
    const std::uint8_t faults = imu.fault_mask.empty() ? 0 : imu.fault_mask[k];
    Vec3 gyro = s[k].gyro_rad_s;
    typename Ukf::Cov Q = Ukf::Cov::Zero();
    for (int a = 0; a < 3; ++a) {
      double rate_noise = p.gyro_noise;
      if (isFaulty(faults, kWx + a)) {
        // Stuck axis: propagate at the estimated bias (zero true rate) with wide uncertainty.
        gyro[a] = ukf.state().gyro_bias_rad_s[a];
        rate_noise = p.fault_rate_noise;
      }
      Q(a, a) = rate_noise * rate_noise * dt;
      if constexpr (N == 6) Q(3 + a, 3 + a) = p.bias_walk * p.bias_walk * dt;
    }
    const auto f = [&](const AttitudeState& x) { return processModel(x, gyro, dt); };
    if (mode == FilterMode::kPredict) {
      ukf.reset(processModel(ukf.state(), gyro, dt), P0);
      record(s[k].t);
      continue;
    }
    if (!ukf.predict(Q, f)) {
      ++out.numerical_resets;
      ukf.reset(processModel(ukf.state(), gyro, dt), P0);
      record(s[k].t);
      continue;
    }
    const Vec3& a = s[k].accel_g;
    const bool accel_faulty = (faults & 0x07u) != 0;
    if (accel_faulty || a.norm() < p.min_accel_g) {
      ++out.rejected_updates;
      record(s[k].t);
      continue;
    }
    const auto m = ukf.predictMeasurement([](const AttitudeState& x) { return gravityModel(x); });
    const Vec3 z = a.normalized();
    const double alpha = measurementScale(a, z - m.z_mean, m.Pzz, R, p);
    if (ukf.update(m, z, alpha * R, m.z_mean)) {
      ++out.updates;
    } else {
      ++out.numerical_resets;
      ukf.reset(ukf.state(), P0);
    }
    record(s[k].t);
  }
  return out;
}

}  // namespace

const char* modeName(FilterMode mode) { return mode == FilterMode::kUkf ? "ukf" : "predict"; }

Quat attitudeFromGravity(const Vec3& accel_g) {
  if (accel_g.norm() < 1e-9) return Quat::Identity();
  const Vec3 up = accel_g.normalized();  // world +z seen in the body frame
  const double roll = std::atan2(up.y(), up.z());
  const double pitch = std::atan2(-up.x(), std::hypot(up.y(), up.z()));
  return fromRollPitchYaw(roll, pitch, 0.0);
}

FilterResult runFilter(const PreparedImu& imu, const FilterParams& params, FilterMode mode) {
  return params.bias_state ? run<6>(imu, params, mode) : run<3>(imu, params, mode);
}

RotationLog FilterResult::asRotationLog() const {
  return {t, q_world_body, std::vector<bool>(t.size(), true)};
}

}  // namespace ukfpano
