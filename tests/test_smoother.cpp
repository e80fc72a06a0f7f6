#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "test_support.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/smoother.hpp"
#include "ukfpano/filter/ukf.hpp"
#include "ukfpano/sim/imu_simulator.hpp"

namespace ukfpano {
namespace {

using test::IsNear;

/// Round-off allowed between two computations of the same rotation (rad).
constexpr double kSameRotationRad = 1e-9;
/// Between the smoothed and the filtered estimate when no measurement was made: the backward
/// pass corrects by G (x_s - x_pred) with x_s == x_pred, so only round-off of the sigma-point
/// mean (tolerance 1e-9 rad per step) accumulates (rad).
constexpr double kNoMeasurementRad = 1e-7;
/// Same, for the gyro-only integration, which skips the UKF's sigma-point mean (rad).
constexpr double kPredictionRad = 1e-6;

struct SmoothRun {
  sim::SimulatedRecording recording;
  PreparedImu imu;
  FilterResult filtered, smoothed;
  Metrics filtered_metrics, smoothed_metrics;
};

SmoothRun simulateAndSmooth(const sim::SimulatorOptions& o, bool bias_state) {
  SmoothRun r;
  r.recording = sim::simulateImu(o);
  r.imu = prepareImu(r.recording.raw, o.sensor);
  FilterParams p;  // shipped
  p.bias_state = bias_state;
  r.filtered = runFilter(r.imu, p, FilterMode::kUkf);
  r.smoothed = runFilter(r.imu, p, FilterMode::kUkf, Smoothing::kRts);
  r.filtered_metrics = *evaluate(r.filtered.asRotationLog(), r.recording.truth);
  r.smoothed_metrics = *evaluate(r.smoothed.asRotationLog(), r.recording.truth);
  return r;
}

/// On simulated motion with known truth (60 s tumbling at up to 2.5 rad/s, 0.05 g linear
/// acceleration, ESE650 noise and quantisation) the smoothed tilt, roll and pitch errors are
/// below the filtered ones for both state sizes, and the heading is left as the filter had it.
TEST(Smoother, SmoothedErrorIsBelowTheFilteredOne) {
  for (std::uint32_t seed : {1u, 2u, 3u})
    for (bool bias_state : {false, true}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + (bias_state ? " 6-D" : " 3-D"));
      const SmoothRun r = simulateAndSmooth({.seed = seed}, bias_state);
      const Metrics& f = r.filtered_metrics;
      const Metrics& s = r.smoothed_metrics;
      EXPECT_EQ(r.smoothed.smoothing, Smoothing::kRts);
      EXPECT_EQ(r.smoothed.t, r.filtered.t);
      EXPECT_LT(s.tilt_mean_deg, f.tilt_mean_deg);
      EXPECT_LT(s.tilt_rms_deg, f.tilt_rms_deg);
      EXPECT_LT(s.roll_rms_deg, f.roll_rms_deg);
      EXPECT_LT(s.pitch_rms_deg, f.pitch_rms_deg);
      EXPECT_LT(s.geodesic_mean_deg, f.geodesic_mean_deg);
      RecordProperty("tilt_mean_deg_filtered_" + std::to_string(seed),
                     std::to_string(f.tilt_mean_deg));
      RecordProperty("tilt_mean_deg_smoothed_" + std::to_string(seed),
                     std::to_string(s.tilt_mean_deg));
    }
}

/// With no measurement at all (every accelerometer channel marked faulty) the smoother has
/// nothing to add: it returns the prediction, mean and covariance, which is the gyro
/// integration of FilterMode::kPredict.
TEST(Smoother, WithoutMeasurementsEqualsThePrediction) {
  for (bool bias_state : {false, true}) {
    SCOPED_TRACE(bias_state ? "6-D" : "3-D");
    const sim::SimulatorOptions o{.duration_s = 20.0, .seed = 4};
    PreparedImu imu = prepareImu(sim::simulateImu(o).raw, o.sensor);
    imu.fault_mask.assign(imu.samples.size(), 0x07u);  // ax, ay, az
    FilterParams p;
    p.bias_state = bias_state;
    const FilterResult filtered = runFilter(imu, p, FilterMode::kUkf);
    const FilterResult smoothed = runFilter(imu, p, FilterMode::kUkf, Smoothing::kRts);
    const FilterResult predicted = runFilter(imu, p, FilterMode::kPredict);
    ASSERT_EQ(smoothed.t.size(), filtered.t.size());
    EXPECT_EQ(smoothed.updates, 0u);
    for (std::size_t k = 0; k < smoothed.t.size(); k += 97) {
      SCOPED_TRACE(k);
      EXPECT_TRUE(IsNear(smoothed.q_world_body[k], filtered.q_world_body[k], kNoMeasurementRad));
      // The 3-D prediction is the gyro integration; the 6-D one also spreads sigma points over
      // the bias, whose mean drifts from it by milliradians.
      if (!bias_state) {
        EXPECT_TRUE(IsNear(smoothed.q_world_body[k], predicted.q_world_body[k], kPredictionRad));
      }
      EXPECT_TRUE(smoothed.attitude_covariance[k].isApprox(filtered.attitude_covariance[k], 1e-6));
    }
  }
}

/// Chi-square band, 95 %, for the mean of M independent 2-dof NEES values: [chi2(0.025, 2M),
/// chi2(0.975, 2M)] / M, from the Wilson-Hilferty approximation (within 1 % for 2M > 50).
std::pair<double, double> chiSquareBand(std::size_t m) {
  const double k = 2.0 * static_cast<double>(m);
  auto quantile = [k](double z) {
    return k * std::pow(1.0 - 2.0 / (9.0 * k) + z * std::sqrt(2.0 / (9.0 * k)), 3);
  };
  constexpr double kZ975 = 1.959964;
  return {quantile(-kZ975) / static_cast<double>(m), quantile(kZ975) / static_cast<double>(m)};
}

/// Samples between two NEES values taken: 1 s, longer than the smoothed error's correlation
/// time (the accelerometer corrects tilt within a few tenths of a second), so the values are
/// close to independent and the band of chiSquareBand applies.
constexpr std::size_t kNeesStride = 100;

/// Consistency: the NEES of the smoothed tilt (the observable part; heading is a gauge) against
/// the simulated truth lies in its chi-square band. The simulation matches the model the
/// covariance assumes: no linear acceleration, and noise densities those of the simulated
/// sensor (white noise plus the quantisation's uniform 1/12 count^2).
TEST(Smoother, TiltNeesIsInItsChiSquareBand) {
  sim::SimulatorOptions o{.linear_accel_g = 0.0, .seed = 5};
  const sim::SimulatedRecording recording = sim::simulateImu(o);
  const PreparedImu imu = prepareImu(recording.raw, o.sensor);
  const Calibration& c = o.sensor;
  FilterParams p;
  p.bias_state = false;
  const double gyro_sigma_rad_s = std::hypot(o.gyro_noise_counts, std::sqrt(1.0 / 12.0)) *
                                  c.gyro_matrix.diagonal().cwiseAbs().mean();
  const double accel_sigma_g = std::hypot(o.accel_noise_counts, std::sqrt(1.0 / 12.0)) *
                               c.accel_matrix.diagonal().cwiseAbs().mean();
  p.gyro_noise = gyro_sigma_rad_s * std::sqrt(1.0 / o.rate_hz);  // per sqrt(Hz)
  p.accel_noise = accel_sigma_g;
  const FilterResult smoothed = runFilter(imu, p, FilterMode::kUkf, Smoothing::kRts);
  double sum = 0;
  std::size_t m = 0;
  for (std::size_t k = 200; k < smoothed.t.size(); k += kNeesStride) {
    const Quat& q_est = smoothed.q_world_body[k];
    const Vec3 e = boxminus(recording.truth.q_world_body[k], q_est);  // body frame
    const Vec3 up = q_est.conjugate() * Vec3::UnitZ();
    Eigen::Matrix<double, 3, 2> B;
    B.col(0) = up.unitOrthogonal();
    B.col(1) = up.cross(B.col(0));
    const Eigen::Vector2d et = B.transpose() * e;
    const Eigen::Matrix2d Pt = B.transpose() * smoothed.attitude_covariance[k] * B;
    sum += et.dot(Pt.ldlt().solve(et));
    ++m;
  }
  const double mean_nees = sum / static_cast<double>(m);
  const auto [lo, hi] = chiSquareBand(m);
  EXPECT_GT(mean_nees, lo);
  EXPECT_LT(mean_nees, hi);
  RecordProperty("smoothed_tilt_nees_mean", std::to_string(mean_nees));
}

/// Through a stuck gyro axis (the ESE650 fault), a 1.5 s gap in the samples and a free-fall
/// span the smoother keeps unit quaternions, finite positive covariances, and a tilt no worse
/// than the filter's, for both state sizes.
TEST(Smoother, RidesThroughFaultsAndGaps) {
  for (bool bias_state : {false, true}) {
    SCOPED_TRACE(bias_state ? "6-D" : "3-D");
    sim::SimulatorOptions o{.seed = 6};
    o.stuck_channels = {{.channel = kWz, .t_start_s = 20.0, .duration_s = 2.8, .count = 382}};
    o.linear_bursts = {{.t_start_s = 35.0, .duration_s = 0.5, .peak_accel_world_g = {0, 0, -1}}};
    sim::SimulatedRecording recording = sim::simulateImu(o);
    // A gap: 1.5 s of samples lost (the clock jumps).
    RawImuLog& raw = recording.raw;
    const auto gap_begin = std::find_if(raw.t.begin(), raw.t.end(),
                                        [](double t) { return t > sim::kStartTimeS + 45.0; });
    const auto gap_end =
        std::find_if(gap_begin, raw.t.end(), [](double t) { return t > sim::kStartTimeS + 46.5; });
    const auto first = gap_begin - raw.t.begin(), last = gap_end - raw.t.begin();
    raw.counts.erase(raw.counts.begin() + first, raw.counts.begin() + last);
    raw.t.erase(gap_begin, gap_end);
    const PreparedImu imu = prepareImu(raw, o.sensor);
    ASSERT_FALSE(imu.faults.empty());
    FilterParams p;
    p.bias_state = bias_state;
    const FilterResult f = runFilter(imu, p, FilterMode::kUkf);
    const FilterResult s = runFilter(imu, p, FilterMode::kUkf, Smoothing::kRts);
    EXPECT_GT(s.rejected_updates, 0u);  // the free fall
    for (std::size_t k = 0; k < s.t.size(); ++k) {
      ASSERT_NEAR(s.q_world_body[k].norm(), 1.0, kSameRotationRad) << k;
      const Eigen::SelfAdjointEigenSolver<Mat3> eig(s.attitude_covariance[k]);
      ASSERT_GT(eig.eigenvalues().minCoeff(), 0.0) << k;
    }
    const Metrics mf = *evaluate(f.asRotationLog(), recording.truth);
    const Metrics ms = *evaluate(s.asRotationLog(), recording.truth);
    EXPECT_LT(ms.tilt_mean_deg, mf.tilt_mean_deg);
    EXPECT_LT(ms.roll_rms_deg + ms.pitch_rms_deg, mf.roll_rms_deg + mf.pitch_rms_deg);
  }
}

/// A refused sample (NaN, time going backwards) is recorded as changing nothing: the smoothed
/// values of the other samples are those of the stream without it, and the refused one
/// repeats the smoothed value of the sample before it.
TEST(Smoother, RefusedSamplesChangeNothing) {
  const sim::SimulatorOptions o{.duration_s = 10.0, .seed = 8};
  const PreparedImu imu = prepareImu(sim::simulateImu(o).raw, o.sensor);
  OrientationSmoother clean, dirty;
  // Refused before the first sample: no record to smooth, the estimate passes through.
  EXPECT_EQ(dirty.update(imu.samples[0].t, imu.samples[0].gyro_rad_s, Vec3::Constant(NAN)).step,
            StepKind::kSkipped);
  const std::size_t bad = 500;
  for (std::size_t k = 0; k < imu.samples.size(); ++k) {
    const ImuSample& s = imu.samples[k];
    clean.update(s.t, s.gyro_rad_s, s.accel_g);
    if (k == bad) {
      EXPECT_EQ(dirty.update(s.t, Vec3::Constant(NAN), s.accel_g).step, StepKind::kSkipped);
      EXPECT_EQ(dirty.update(s.t - 1.0, s.gyro_rad_s, s.accel_g).step, StepKind::kSkipped);
    }
    dirty.update(s.t, s.gyro_rad_s, s.accel_g);
  }
  ASSERT_EQ(dirty.size(), clean.size() + 3);
  const auto a = clean.smooth();
  const auto b = dirty.smooth();
  EXPECT_EQ(b[0].step, StepKind::kSkipped);
  for (std::size_t k = 0; k < a.size(); ++k) {
    const std::size_t j = k < bad ? k + 1 : k + 3;
    ASSERT_TRUE(IsNear(a[k].q_world_body, b[j].q_world_body, kSameRotationRad)) << k;
  }
  for (std::size_t j : {bad + 1, bad + 2}) {
    EXPECT_EQ(b[j].step, StepKind::kSkipped);
    EXPECT_TRUE(IsNear(b[j].q_world_body, a[bad - 1].q_world_body, kSameRotationRad));
  }
}

/// Memory is linear in the samples: the stated bytes per sample.
TEST(Smoother, StatesItsMemoryPerSample) {
  FilterParams p;
  p.bias_state = false;
  const std::size_t b3 = OrientationSmoother::bytesPerSample(p);
  p.bias_state = true;
  const std::size_t b6 = OrientationSmoother::bytesPerSample(p);
  EXPECT_LT(b3, b6);
  EXPECT_LE(b6, 1200u);  // the figure docs/filter.md states: at most 1.2 KB per sample
  EXPECT_LE(b3, 600u);   // and 0.6 KB with the 3-D state
}

/// For a process that is linear in the tangent space (3-D state: q' = q Exp(w dt), so a
/// perturbation d at q maps to Exp(-w dt) d at q'), the cross-covariance is P A^T with
/// A = R(w dt)^T, whatever Q (the statistical linearisation removes the process noise).
TEST(Smoother, CrossCovarianceOfALinearProcessIsPAT) {
  Mat3 P;
  P << 0.02, 0.004, -0.001, 0.004, 0.03, 0.002, -0.001, 0.002, 0.01;
  QuaternionUkf<3> ukf({fromRollPitchYaw(0.3, -0.2, 1.0), Vec3::Zero()}, P);
  const Vec3 gyro(0.4, -1.1, 2.0);
  const double dt = 0.01;
  const Mat3 Q = Mat3::Identity() * 1e-3;
  ASSERT_TRUE(ukf.predict(Q, [&](const AttitudeState& x) { return processModel(x, gyro, dt); }));
  const Mat3 A = expMap(gyro * dt).toRotationMatrix().transpose();
  constexpr double kCrossTolerance = 1e-8;  // rad^2: the sigma mean's 1e-9 rad and round-off
  EXPECT_TRUE((ukf.predictionCrossCovariance() - P * A.transpose()).cwiseAbs().maxCoeff() <
              kCrossTolerance);
}

/// The right Jacobians: Exp(d + e) = Exp(d) Exp(Jr(d) e) to second order in e, and Jr^-1 is
/// its inverse, at small and large angles.
TEST(Smoother, RightJacobiansMatchTheExponential) {
  constexpr double kStep = 1e-6;
  constexpr double kJacobianTolerance = 1e-5;  // first-order finite differences at kStep
  for (const Vec3& d : {Vec3(1e-6, -2e-6, 0.5e-6), Vec3(0.3, -0.2, 0.1), Vec3(1.5, 2.0, -0.7)}) {
    const Mat3 J = rightJacobian(d);
    Mat3 numeric;
    for (int i = 0; i < 3; ++i)
      numeric.col(i) = boxminus(expMap(d + kStep * Vec3::Unit(i)), expMap(d)) / kStep;
    EXPECT_LT((J - numeric).cwiseAbs().maxCoeff(), kJacobianTolerance) << d.transpose();
    EXPECT_LT((rightJacobianInverse(d) * J - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

/// The time shifts scanned for a lag against the truth (s): -30..+30 ms in 1 ms steps, three
/// IMU periods either way (an estimate stamped one sample early or late is 10 ms off).
constexpr double kLagScanS = 0.030, kLagStepS = 0.001;
/// The lag allowed at the minimum (s): one scan step. The simulated gyro reports the mean rate
/// over the interval ending at its stamp, as the process model takes it, so neither log lags.
constexpr double kMaxLagS = 0.001;

/// The shift (s) that minimises the mean geodesic error of `estimate` against `truth`.
double bestLag(const FilterResult& estimate, const RotationLog& truth) {
  double best_lag = 0, best_error = INFINITY;
  const int steps = int(std::lround(kLagScanS / kLagStepS));
  for (int k = -steps; k <= steps; ++k) {
    const double lag = k * kLagStepS;
    const Metrics m = *evaluate(estimate.asRotationLog(), truth, {.vicon_lag_s = lag});
    if (m.geodesic_mean_deg < best_error) best_error = m.geodesic_mean_deg, best_lag = lag;
  }
  return best_lag;
}

/// Mean error (deg) of the relative rotations q_i^-1 q_i+m against the truth's: what the
/// registration's relative priors between frames m samples apart take from the estimate.
double relativeErrorDeg(const std::vector<Quat>& estimate, const std::vector<Quat>& truth,
                        std::size_t m) {
  double sum_rad = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i + m < estimate.size(); ++i, ++n) {
    const Quat d_estimate = estimate[i].conjugate() * estimate[i + m];
    const Quat d_truth = truth[i].conjugate() * truth[i + m];
    sum_rad += Eigen::AngleAxisd(d_estimate * d_truth.conjugate()).angle();
  }
  return sum_rad / double(n) * 180.0 / std::numbers::pi;
}

/// The smoothed log is not shifted in time against the filtered one (issue 18: a sample's
/// smoothed estimate stamped with a neighbour's time, or combined with the wrong prediction,
/// would move the minimum by 10 ms): on simulated tumbling with known truth both logs fit
/// the truth best at zero shift.
TEST(Smoother, SmoothedLogHasNoTimeLag) {
  for (std::uint32_t seed : {1u, 2u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SmoothRun r = simulateAndSmooth({.seed = seed}, false);
    EXPECT_NEAR(bestLag(r.filtered, r.recording.truth), 0.0, kMaxLagS);
    EXPECT_NEAR(bestLag(r.smoothed, r.recording.truth), 0.0, kMaxLagS);
  }
}

/// The smoothed rotations are a better registration prior than the filtered ones at every
/// frame spacing the relative priors use (0.1 s at 10 Hz to 1 s at 1 Hz) and beyond, on the
/// demo's panorama capture as on tumbling: the backward pass spreads each tilt correction
/// over the samples before it instead of applying it in one step.
TEST(Smoother, SmoothedRelativeRotationsAreNearerTheTruth) {
  for (const sim::Motion motion : {sim::Motion::kRandom, sim::Motion::kPanoramaCapture}) {
    SCOPED_TRACE(motion == sim::Motion::kRandom ? "tumbling" : "panorama capture");
    sim::SimulatorOptions o{.seed = 1};
    o.motion = motion;
    const SmoothRun r = simulateAndSmooth(o, false);
    const std::vector<Quat>& truth = r.recording.truth.q_world_body;
    ASSERT_EQ(truth.size(), r.smoothed.q_world_body.size());
    for (std::size_t m : {1u, 10u, 50u, 100u, 500u}) {
      SCOPED_TRACE("spacing " + std::to_string(m));
      const double smoothed = relativeErrorDeg(r.smoothed.q_world_body, truth, m);
      const double filtered = relativeErrorDeg(r.filtered.q_world_body, truth, m);
      std::printf("%s, %zu samples apart: smoothed %.3f deg, filtered %.3f deg\n",
                  motion == sim::Motion::kRandom ? "tumbling" : "panorama capture", m, smoothed,
                  filtered);
      EXPECT_LT(smoothed, filtered);
    }
  }
}

}  // namespace
}  // namespace ukfpano
