#include "ukfpano/sim/imu_simulator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>

#include "ukfpano/core/ensure.hpp"

namespace ukfpano::sim {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
/// Substeps per sample interval on which the random motion is integrated.
constexpr int kSubsteps = 16;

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

/// At most `peak` in magnitude; the default band, 0.05-0.8 Hz, is slow hand-held motion.
Smooth makeSmooth(std::mt19937& rng, double peak, double f_lo_hz = 0.05, double f_hi_hz = 0.8) {
  std::uniform_real_distribution<double> f(f_lo_hz, f_hi_hz), ph(0, 2 * std::numbers::pi);
  Smooth s;
  for (std::size_t i = 0; i < s.amp.size(); ++i) {
    s.amp[i] = peak / 4.0;
    s.freq[i] = f(rng);
    s.phase[i] = ph(rng);
  }
  return s;
}

double clampCount(double v) { return std::clamp(std::round(v), 0.0, 1023.0); }

/// Motion fades in after the static start (C1-smooth ramp over 0.5 s).
double fadeIn(double t, double static_s) {
  const double s = std::clamp((t - static_s) / 0.5, 0.0, 1.0);
  return s * s * (3 - 2 * s);
}

/// World-frame linear acceleration (g): the smooth hand-held part, faded in after the static
/// start, plus the bursts.
Vec3 linearAccelWorld(const std::array<Smooth, 3>& smooth, const SimulatorOptions& o, double t) {
  Vec3 a = Vec3(smooth[0](t), smooth[1](t), smooth[2](t)) * fadeIn(t, o.static_s);
  for (const LinearBurst& b : o.linear_bursts) {
    const double u = (t - b.t_start_s) / b.duration_s;
    if (u > 0 && u < 1) a += b.peak_accel_world_g * 0.5 * (1 - std::cos(kTwoPi * u));
  }
  return a;
}

/// Progress in [0, 1] through a start-stop move at u in [0, 1] of its duration. The speed is
/// proportional to (1 - cos 2 pi u)(1 + a sin(2 pi k u + phase)): zero at both ends (the move
/// starts and ends at rest, C2-smooth), and for a > 0 it speeds up and slows down k times in
/// between; a <= 1 keeps it from reversing. In closed form: the sinusoids of the product
/// integrate to zero over [0, 1], so the speed's mean is 1 and the move ends exactly at 1.
struct MoveProfile {
  static constexpr double kSwings = 3;  ///< k
  double a = 0.0;
  double phase = 0.0;

  double operator()(double u) const {
    if (u <= 0) return 0;
    if (u >= 1) return 1;
    return integral(u) - integral(0);
  }
  double integral(double u) const {
    constexpr double k = kSwings;
    const double th = kTwoPi * u;
    return u - std::sin(th) / kTwoPi +
           a * (-std::cos(k * th + phase) / (kTwoPi * k) +
                (std::cos((k + 1) * th + phase) / (k + 1) +
                 std::cos((k - 1) * th + phase) / (k - 1)) /
                    (2 * kTwoPi));
  }
};

/// q_world_body of a panorama capture at simulated time t: the rows' tilts and yaw turns, the
/// slow roll about the optical axis, then the hand jitter in the body frame; roll and jitter
/// fade in after the static start, whose pose looks level at the horizon.
struct CapturePose {
  std::vector<CaptureRow> rows;
  std::vector<MoveProfile> turns;  ///< one per row
  double row_change_s = 0.0;
  double static_s = 0.0;
  Smooth roll_rad;
  std::array<Smooth, 3> jitter_rad;

  Quat operator()(double t) const {
    const MoveProfile tilt;  // a plain start-stop move: the speed swings are the turns'
    double elevation_rad = 0.0;
    double yaw_rad = 0.0;
    for (std::size_t i = 0; i < rows.size() && t >= rows[i].t_change_s; ++i) {
      const CaptureRow& row = rows[i];
      elevation_rad +=
          (row.elevation_rad - elevation_rad) * tilt((t - row.t_change_s) / row_change_s);
      yaw_rad += row.direction * kTwoPi *
                 turns[i]((t - row.t_turn_start_s) / (row.t_turn_end_s - row.t_turn_start_s));
    }
    const double fade = fadeIn(t, static_s);
    const Vec3 wobble_rad = Vec3(jitter_rad[0](t), jitter_rad[1](t), jitter_rad[2](t)) * fade;
    // Pitch is minus the optical axis' elevation: R_y(pitch) turns +x towards -z.
    return fromRollPitchYaw(roll_rad(t) * fade, -elevation_rad, yaw_rad) * expMap(wobble_rad);
  }
};

CapturePose makeCapturePose(const SimulatorOptions& o, std::mt19937& rng) {
  const PanoramaCapture& c = o.capture;
  UKFPANO_ENSURE(c.speed_variation >= 0 && c.speed_variation <= 1);
  CapturePose p;
  p.rows = panoramaCaptureRows(o);
  p.row_change_s = c.row_change_s;
  p.static_s = o.static_s;
  p.roll_rad = makeSmooth(rng, c.roll_deg * kRadPerDeg);
  const double jitter_rad = c.jitter_deg * kRadPerDeg;
  p.jitter_rad = {makeSmooth(rng, jitter_rad, 0.5, 4.0), makeSmooth(rng, jitter_rad, 0.5, 4.0),
                  makeSmooth(rng, jitter_rad, 0.5, 4.0)};
  std::uniform_real_distribution<double> phase(0, kTwoPi);
  for (std::size_t i = 0; i < p.rows.size(); ++i)
    p.turns.push_back({.a = c.speed_variation, .phase = phase(rng)});
  return p;
}

/// Samples a motion as the ESE650 would: jittered sample times, the body rate at each sample
/// time (a sampled gyro, not an integrating one), gravity plus linear acceleration, through the
/// inverse calibration, with noise, 10-bit quantisation and the stuck channels.
/// `advance(q, t, dt)` moves q_world_body over [t, t + dt] and returns the body rate (rad/s)
/// at t + dt; `linear_world_g(t)` is the linear acceleration (g).
template <class Advance, class LinearAccel>
SimulatedRecording sampleImu(const SimulatorOptions& o, std::mt19937& rng, Quat q, Advance advance,
                             LinearAccel linear_world_g) {
  std::normal_distribution<double> gyro_noise(0.0, o.gyro_noise_counts),
      accel_noise(0.0, o.accel_noise_counts);
  std::uniform_real_distribution<double> jitter(-o.dt_jitter, o.dt_jitter);
  const Mat3 G_inv = o.sensor.gyro_matrix.inverse();
  const Mat3 A_inv = o.sensor.accel_matrix.inverse();
  const double period = 1.0 / o.rate_hz;
  SimulatedRecording rec;
  double t = 0.0;
  while (t <= o.duration_s) {
    const double dt = period * (1.0 + jitter(rng));
    const Vec3 rate = advance(q, t, dt);
    t += dt;
    const Vec3 up_body = q.conjugate() * Vec3::UnitZ();
    const Vec3 specific_force = up_body + q.conjugate() * linear_world_g(t);
    const Vec3 gyro_counts = G_inv * rate + o.gyro_bias_counts;
    const Vec3 accel_counts = A_inv * (specific_force - o.sensor.accel_offset_g);
    Vec6 c;
    for (int i = 0; i < 3; ++i) {
      c[i] = clampCount(accel_counts[i] + accel_noise(rng));
      c[3 + i] = clampCount(gyro_counts[i] + gyro_noise(rng));
    }
    for (const StuckChannel& s : o.stuck_channels)
      if (t >= s.t_start_s && t < s.t_start_s + s.duration_s) c[s.channel] = s.count;
    rec.raw.t.push_back(kStartTimeS + t);
    rec.raw.counts.push_back(c);
    rec.truth.t.push_back(kStartTimeS + t);
    rec.truth.q_world_body.push_back(q);
    rec.truth.valid.push_back(true);
  }
  return rec;
}

SimulatedRecording simulateRandomMotion(const SimulatorOptions& o, std::mt19937& rng) {
  const std::array<Smooth, 3> rate = {makeSmooth(rng, o.max_rate_rad_s),
                                      makeSmooth(rng, o.max_rate_rad_s),
                                      makeSmooth(rng, o.max_rate_rad_s)};
  const std::array<Smooth, 3> lin = {makeSmooth(rng, o.linear_accel_g),
                                     makeSmooth(rng, o.linear_accel_g),
                                     makeSmooth(rng, o.linear_accel_g)};
  auto omega = [&](double t) -> Vec3 {
    return Vec3(rate[0](t), rate[1](t), rate[2](t)) * fadeIn(t, o.static_s);
  };
  // Integrated on the substeps, each turned at its midpoint rate.
  auto advance = [&](Quat& q, double t, double dt) {
    for (int s = 0; s < kSubsteps; ++s) {
      const double h = dt / kSubsteps;
      q = boxplus(q, omega(t + (s + 0.5) * h) * h).normalized();
    }
    return omega(t + dt);
  };
  return sampleImu(o, rng, fromRollPitchYaw(0.1, -0.05, 0.3), advance,
                   [&](double t) { return linearAccelWorld(lin, o, t); });
}

SimulatedRecording simulatePanoramaCapture(const SimulatorOptions& o, std::mt19937& rng) {
  const CapturePose pose = makeCapturePose(o, rng);
  const std::array<Smooth, 3> lin = {makeSmooth(rng, o.linear_accel_g),
                                     makeSmooth(rng, o.linear_accel_g),
                                     makeSmooth(rng, o.linear_accel_g)};
  // The pose is known in closed form: the body rate at t + dt by a central difference over
  // +-0.1 ms (its error is O(h^2), far below the gyro's quantisation).
  auto advance = [&](Quat& q, double t, double dt) {
    constexpr double h = 1e-4;
    q = pose(t + dt);
    return Vec3(boxminus(pose(t + dt + h), pose(t + dt - h)) / (2 * h));
  };
  return sampleImu(o, rng, pose(0.0), advance,
                   [&](double t) { return linearAccelWorld(lin, o, t); });
}

}  // namespace

SimulatedRecording simulateImu(const SimulatorOptions& o) {
  std::mt19937 rng(o.seed);
  return o.motion == Motion::kPanoramaCapture ? simulatePanoramaCapture(o, rng)
                                              : simulateRandomMotion(o, rng);
}

std::vector<CaptureRow> panoramaCaptureRows(const SimulatorOptions& o) {
  const PanoramaCapture& c = o.capture;
  UKFPANO_ENSURE(!c.row_elevations_deg.empty());
  // A pause after the static start, then per row: tilt, pause, turn, pause.
  const double turn_s =
      (o.duration_s - o.static_s - c.pause_s) / static_cast<double>(c.row_elevations_deg.size()) -
      c.row_change_s - 2 * c.pause_s;
  UKFPANO_ENSURE(turn_s > 0);
  std::vector<CaptureRow> rows;
  double t = o.static_s + c.pause_s;
  int direction = 1;
  for (const double elevation_deg : c.row_elevations_deg) {
    CaptureRow& r = rows.emplace_back();
    r.elevation_rad = elevation_deg * kRadPerDeg;
    r.t_change_s = t;
    r.t_turn_start_s = t + c.row_change_s + c.pause_s;
    r.t_turn_end_s = r.t_turn_start_s + turn_s;
    r.direction = direction;
    t = r.t_turn_end_s + c.pause_s;
    direction = -direction;
  }
  return rows;
}

}  // namespace ukfpano::sim
