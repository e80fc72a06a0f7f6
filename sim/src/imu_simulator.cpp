#include "ukfpano/sim/imu_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace ukfpano::sim {
namespace {

/// Smooth band-limited signal: a sum of sinusoids with fixed random phases.
struct Smooth {
  std::array<double, 4> amp{}, freq{}, phase{};
  double operator()(double t) const {
    double v = 0;
    for (std::size_t i = 0; i < amp.size(); ++i)
      v += amp[i] * std::sin(2 * std::numbers::pi * freq[i] * t + phase[i]);
    return v;
  }
};

Smooth makeSmooth(std::mt19937& rng, double peak) {
  std::uniform_real_distribution<double> f(0.05, 0.8), ph(0, 2 * std::numbers::pi);
  Smooth s;
  for (std::size_t i = 0; i < s.amp.size(); ++i) {
    s.amp[i] = peak / 4.0;
    s.freq[i] = f(rng);
    s.phase[i] = ph(rng);
  }
  return s;
}

double clampCount(double v) { return std::clamp(std::round(v), 0.0, 1023.0); }

}  // namespace

SimulatedRecording simulateImu(const SimulatorOptions& o) {
  std::mt19937 rng(o.seed);
  const std::array<Smooth, 3> rate = {makeSmooth(rng, o.max_rate_rad_s),
                                      makeSmooth(rng, o.max_rate_rad_s),
                                      makeSmooth(rng, o.max_rate_rad_s)};
  const std::array<Smooth, 3> lin = {makeSmooth(rng, o.linear_accel_g),
                                     makeSmooth(rng, o.linear_accel_g),
                                     makeSmooth(rng, o.linear_accel_g)};
  std::normal_distribution<double> gyro_noise(0.0, o.gyro_noise_counts),
      accel_noise(0.0, o.accel_noise_counts);
  std::uniform_real_distribution<double> jitter(-o.dt_jitter, o.dt_jitter);
  // Motion fades in after the static start (C1-smooth ramp over 0.5 s).
  auto envelope = [&](double t) {
    const double s = std::clamp((t - o.static_s) / 0.5, 0.0, 1.0);
    return s * s * (3 - 2 * s);
  };
  auto omega = [&](double t) -> Vec3 {
    return Vec3(rate[0](t), rate[1](t), rate[2](t)) * envelope(t);
  };

  const Mat3 G_inv = o.sensor.gyro_matrix.inverse();
  const Mat3 A_inv = o.sensor.accel_matrix.inverse();
  const double period = 1.0 / o.rate_hz;
  const double t_start = 1.0e9;  // Unix-like seconds, as in real files
  SimulatedRecording rec;
  Quat q = fromRollPitchYaw(0.1, -0.05, 0.3);
  double t = 0.0;
  constexpr int kSubsteps = 16;
  while (t <= o.duration_s) {
    // Mean rate over the sample interval (what a band-limited gyro reports), integrated
    // with the exact exponential on fine substeps.
    const double dt = period * (1.0 + jitter(rng));
    Vec3 mean_rate = Vec3::Zero();
    for (int s = 0; s < kSubsteps; ++s) {
      const double h = dt / kSubsteps;
      const Vec3 w = omega(t + (s + 0.5) * h);
      q = boxplus(q, w * h).normalized();
      mean_rate += w / kSubsteps;
    }
    t += dt;
    const Vec3 up_body = q.conjugate() * Vec3::UnitZ();
    const Vec3 linear_world = Vec3(lin[0](t), lin[1](t), lin[2](t)) * envelope(t);
    const Vec3 specific_force = up_body + q.conjugate() * linear_world;
    const Vec3 gyro_counts = G_inv * mean_rate + o.gyro_bias_counts;
    const Vec3 accel_counts = A_inv * (specific_force - o.sensor.accel_offset_g);
    Vec6 c;
    for (int i = 0; i < 3; ++i) {
      c[i] = clampCount(accel_counts[i] + accel_noise(rng));
      c[3 + i] = clampCount(gyro_counts[i] + gyro_noise(rng));
    }
    rec.raw.t.push_back(t_start + t);
    rec.raw.counts.push_back(c);
    rec.truth.t.push_back(t_start + t);
    rec.truth.q_world_body.push_back(q);
    rec.truth.valid.push_back(true);
  }
  return rec;
}

}  // namespace ukfpano::sim
