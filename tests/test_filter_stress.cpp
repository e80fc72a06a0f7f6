/// Numerical stress of the streaming filter: long random fast motion, degenerate time steps,
/// free fall, saturation, gimbal attitudes. Bounds are stated per test and asserted; tilt is
/// the angle between the estimated and the true "up" direction (heading is unobservable from
/// gravity and is not bounded here).
#include <optional>
#include <random>
#include <utility>

#include "test_support.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/orientation_filter.hpp"

namespace ukfpano {
namespace {

constexpr double kDeg = M_PI / 180.0;

double tiltError(const Quat& estimate, const Quat& truth) {
  const Vec3 up_est = estimate.conjugate() * Vec3::UnitZ();
  const Vec3 up_true = truth.conjugate() * Vec3::UnitZ();
  return std::acos(std::clamp(up_est.dot(up_true), -1.0, 1.0));
}

/// Ground truth from a continuous, piecewise-linear rate (a new rate drawn now and then is
/// reached by the end of that interval), integrated on substeps, and the readings a real IMU
/// would give at each sample time (noise, optional linear acceleration and clipping).
struct Motion {
  std::mt19937 rng{42};
  Quat q = Quat::Identity();
  Vec3 rate = Vec3::Zero();
  double t = 0.0;
  double max_rate = 8.0;      ///< rad/s per axis
  double gyro_sigma = 0.01;   ///< rad/s
  double accel_sigma = 0.01;  ///< g
  double linear_g = 0.05;     ///< 1-sigma random linear acceleration
  double gyro_clip = 1e9, accel_clip = 1e9;
  std::optional<Vec3> ramp_to;  ///< the rate the next step ramps to, instead of a random one

  struct Reading {
    double t;
    Vec3 gyro, accel;
  };
  Reading step(double dt) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::normal_distribution<double> n(0.0, 1.0);
    const Vec3 start = rate;
    if (u(rng) > 0.96) rate = test::draw3(u, rng) * max_rate;  // a new rate now and then
    if (ramp_to) rate = *std::exchange(ramp_to, std::nullopt);
    constexpr int kSubsteps = 8;
    for (int s = 0; s < kSubsteps; ++s) {
      const double f = (s + 0.5) / kSubsteps;
      q = (q * expMap(((1.0 - f) * start + f * rate) * (dt / kSubsteps))).normalized();
    }
    t += dt;
    Vec3 gyro = rate + gyro_sigma * test::draw3(n, rng);
    const Vec3 accel_noise = test::draw3(n, rng);  // drawn before the linear acceleration
    const Vec3 linear = test::draw3(n, rng);
    Vec3 accel = q.conjugate() * Vec3::UnitZ() + linear_g * linear + accel_sigma * accel_noise;
    gyro = gyro.cwiseMax(-gyro_clip).cwiseMin(gyro_clip);
    accel = accel.cwiseMax(-accel_clip).cwiseMin(accel_clip);
    return {t, gyro, accel};
  }
};

::testing::AssertionResult Healthy(const OrientationEstimate& e) {
  if (!e.q_world_body.coeffs().allFinite() || std::abs(e.q_world_body.norm() - 1.0) > 1e-9)
    return ::testing::AssertionFailure() << "quaternion " << e.q_world_body.coeffs().transpose();
  const Mat3& P = e.attitude_covariance;
  if (!P.allFinite()) return ::testing::AssertionFailure() << "non-finite covariance";
  if ((P - P.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + P.cwiseAbs().maxCoeff()))
    return ::testing::AssertionFailure() << "asymmetric covariance\n" << P;
  if (Eigen::LLT<Mat3>(P).info() != Eigen::Success || P.diagonal().minCoeff() <= 0.0)
    return ::testing::AssertionFailure() << "covariance not positive definite\n" << P;
  return ::testing::AssertionSuccess();
}

/// Worst tilt over the million random steps (deg). Measured 0.82 deg with both states
/// (2026-12-22, the continuous rate); 10 % margin (was 3 deg).
constexpr double kRandomMotionTiltDeg = 0.9;

/// Stated bound: 10^6 steps (about 2.8 h at 100 Hz) of rates up to 8 rad/s per axis, changing
/// at random, 0.05 g linear acceleration: the covariance stays symmetric positive definite,
/// the quaternion unit, and tilt within kRandomMotionTiltDeg at every step after the first
/// second.
void stressRandomMotion(bool bias_state) {
  FilterParams p;  // shipped
  p.bias_state = bias_state;
  OrientationFilter filter(p);
  Motion m;
  filter.initialize(0.0, m.q);
  double worst_tilt = 0.0;
  std::size_t unhealthy = 0;
  for (int k = 0; k < 1'000'000; ++k) {
    const Motion::Reading r = m.step(0.01);
    const OrientationEstimate& e = filter.update(r.t, r.gyro, r.accel);
    if (!Healthy(e)) {
      if (++unhealthy < 5) ADD_FAILURE() << "step " << k << ": " << Healthy(e).message();
      continue;
    }
    if (k >= 100) worst_tilt = std::max(worst_tilt, tiltError(e.q_world_body, m.q));
  }
  EXPECT_EQ(unhealthy, 0u);
  EXPECT_LT(worst_tilt, kRandomMotionTiltDeg * kDeg)
      << "worst tilt " << worst_tilt / kDeg << " deg";
  EXPECT_EQ(filter.skipped(), 0u);
  std::printf("%s state: worst tilt %.2f deg over 1e6 steps, %zu resets\n",
              bias_state ? "6-D" : "3-D", worst_tilt / kDeg, filter.resets());
}

TEST(FilterStress, MillionStepsOfFastRandomMotion3D) { stressRandomMotion(false); }
TEST(FilterStress, MillionStepsOfFastRandomMotion6D) { stressRandomMotion(true); }

/// Tilt 2 s after each gap of 1-5 s (deg). Measured 0.37, 0.31, 0.06, 0.49, 0.27 deg
/// (2026-12-22, the continuous rate; integrating each interval at its end's rate instead of
/// the trapezoid gave 0.94, 0.23, 0.74, 0.26, 0.42); 12-17 % margin (rounded; was 5 deg after
/// every gap).
constexpr double kTiltAfterGapDeg[5] = {0.43, 0.36, 0.07, 0.56, 0.31};

/// Degenerate time: repeated timestamps (dt = 0) and gaps of 1-5 s (the mean of the gyro
/// readings before and after the gap is applied over the whole gap). Stated bound: healthy
/// throughout, and tilt back under kTiltAfterGapDeg within 2 s of data after each gap.
TEST(FilterStress, ZeroDtAndGapsOfSeconds) {
  OrientationFilter filter(FilterParams{});
  Motion m;
  m.max_rate = 2.0;
  filter.initialize(0.0, m.q);
  for (int gap = 0; gap < 5; ++gap) {
    for (int k = 0; k < 300; ++k) {
      const Motion::Reading r = m.step(0.01);
      ASSERT_TRUE(Healthy(filter.update(r.t, r.gyro, r.accel)));
      ASSERT_TRUE(Healthy(filter.update(r.t, r.gyro, r.accel)));  // duplicate sample
    }
    const Motion::Reading after_gap = m.step(1.0 + gap);
    ASSERT_TRUE(Healthy(filter.update(after_gap.t, after_gap.gyro, after_gap.accel)));
    for (int k = 0; k < 200; ++k) {
      const Motion::Reading r = m.step(0.01);
      ASSERT_TRUE(Healthy(filter.update(r.t, r.gyro, r.accel)));
    }
    const double tilt = tiltError(filter.estimate().q_world_body, m.q);
    std::printf("gap of %d s: tilt %.2f deg 2 s later\n", 1 + gap, tilt / kDeg);
    EXPECT_LT(tilt, kTiltAfterGapDeg[gap] * kDeg) << "gap " << 1 + gap;
  }
  EXPECT_EQ(filter.skipped(), 0u);
}

/// Tilt after 3 s of clean data following free fall and saturation (deg). Measured 1.750 deg
/// (2026-12-15); 14 % margin (was 5 deg).
constexpr double kTiltAfterSaturationDeg = 2.0;

/// Free fall (|a| ~ 0 for 2 s) and saturation (accelerometer clipped at 1.2 g, gyro at
/// 4 rad/s while the motion reaches 8): no update is made in free fall, nothing goes
/// non-finite, and tilt recovers under kTiltAfterSaturationDeg within 3 s of clean data
/// afterwards.
TEST(FilterStress, FreeFallAndSaturation) {
  OrientationFilter filter(FilterParams{});
  Motion m;
  m.max_rate = 3.0;
  filter.initialize(0.0, m.q);
  for (int k = 0; k < 200; ++k) {
    const Motion::Reading r = m.step(0.01);
    filter.update(r.t, r.gyro, r.accel);
  }
  const std::size_t rejected_before = filter.rejected();
  for (int k = 0; k < 200; ++k) {  // free fall: the accelerometer reads noise only
    Motion::Reading r = m.step(0.01);
    r.accel = 0.02 * r.accel;
    const OrientationEstimate& e = filter.update(r.t, r.gyro, r.accel);
    ASSERT_TRUE(Healthy(e));
    EXPECT_EQ(e.step, StepKind::kPredicted);
  }
  EXPECT_EQ(filter.rejected() - rejected_before, 200u);
  m.max_rate = 8.0;
  m.gyro_clip = 4.0;
  m.accel_clip = 1.2;
  m.linear_g = 0.5;
  for (int k = 0; k < 500; ++k) {
    const Motion::Reading r = m.step(0.01);
    ASSERT_TRUE(Healthy(filter.update(r.t, r.gyro, r.accel)));
  }
  m.max_rate = 1.0;
  m.ramp_to = Vec3::Zero();
  m.gyro_clip = m.accel_clip = 1e9;
  m.linear_g = 0.05;
  for (int k = 0; k < 300; ++k) {
    const Motion::Reading r = m.step(0.01);
    ASSERT_TRUE(Healthy(filter.update(r.t, r.gyro, r.accel)));
  }
  const double tilt = tiltError(filter.estimate().q_world_body, m.q);
  std::printf("after free fall and saturation: tilt %.2f deg\n", tilt / kDeg);
  EXPECT_LT(tilt, kTiltAfterSaturationDeg * kDeg);
}

/// Tilt at +-90 deg pitch. Both measured 2.1e-8 rad (1.2e-6 deg), the resolution of acos near 1,
/// after the initialisation and at worst over the run (2026-12-15); the bounds leave a few
/// times that (were 1e-6 rad and 1 deg).
constexpr double kPoleInitialTiltRad = 1e-7;
constexpr double kPoleTiltDeg = 1e-5;

/// Pitch at exactly +-90 deg (roll and yaw degenerate in Euler angles, not in quaternions):
/// initialised from gravity alone and held for 10 s, then rotated about the vertical body
/// axis. Stated bound: tilt under kPoleTiltDeg throughout.
TEST(FilterStress, PitchAtPlusMinus90Degrees) {
  for (double pitch : {90 * kDeg, -90 * kDeg}) {
    const Quat q0 = fromRollPitchYaw(0.0, pitch, 0.3);
    OrientationFilter filter(FilterParams{});
    const Vec3 up = q0.conjugate() * Vec3::UnitZ();
    filter.update(0.0, Vec3::Zero(), up);
    EXPECT_LT(tiltError(filter.estimate().q_world_body, q0), kPoleInitialTiltRad);
    Quat q = q0;
    const Vec3 spin = up * 1.5;  // about world vertical, seen in the body frame
    double worst = 0.0;
    for (int k = 1; k <= 1000; ++k) {
      if (k > 500) q = q * expMap(spin * 0.01);
      const OrientationEstimate& e =
          filter.update(0.01 * k, k > 500 ? spin : Vec3::Zero(), q.conjugate() * Vec3::UnitZ());
      ASSERT_TRUE(Healthy(e)) << "pitch " << pitch;
      worst = std::max(worst, tiltError(e.q_world_body, q));
    }
    std::printf("pitch %+.0f deg: worst tilt %.3f deg\n", pitch / kDeg, worst / kDeg);
    EXPECT_LT(worst, kPoleTiltDeg * kDeg) << "pitch " << pitch / kDeg;
  }
}

/// Largest error of an estimate equal to the truth, lost frames skipped (deg). Measured exactly
/// 0 (2026-12-15); a small absolute margin (was 1e-3 deg).
constexpr double kNanViconMaxErrorDeg = 1e-5;

/// Vicon with NaN frames (tracking lost; the loader marks them invalid) and a run of frames
/// that are all NaN: the metrics skip them and stay finite.
TEST(FilterStress, ViconWithNanFramesGivesFiniteMetrics) {
  RotationLog estimate, vicon;
  std::size_t lost_frames = 0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 1000; ++k) {
    const double t = 0.01 * k;
    const Quat q(Eigen::AngleAxisd(0.5 * t, Vec3(1, 2, 3).normalized()));
    estimate.t.push_back(t);
    estimate.q_world_body.push_back(q);
    estimate.valid.push_back(true);
    const bool lost = k % 7 == 0 || (k > 400 && k < 600);
    lost_frames += lost;
    vicon.t.push_back(t);
    vicon.q_world_body.push_back(lost ? Quat(nan, nan, nan, nan) : q);
    vicon.valid.push_back(!lost);
  }
  const std::optional<Metrics> m = evaluate(estimate, vicon);
  ASSERT_TRUE(m.has_value());
  EXPECT_TRUE(std::isfinite(m->geodesic_mean_deg) && std::isfinite(m->geodesic_max_deg) &&
              std::isfinite(m->roll_rms_deg) && std::isfinite(m->yaw_rms_deg));
  EXPECT_LT(m->geodesic_max_deg, kNanViconMaxErrorDeg);
  EXPECT_GE(m->frames_skipped, lost_frames);
  EXPECT_EQ(m->frames_evaluated + m->frames_skipped, 1000u);
}

}  // namespace
}  // namespace ukfpano
