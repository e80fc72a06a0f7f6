#include "test_support.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/sim/imu_simulator.hpp"
#include "ukfpano/io/json_io.hpp"

namespace ukfpano {
namespace {

struct SimRun {
  sim::SimulatedRecording recording;
  PreparedImu imu;
  FilterResult ukf;
  FilterResult predict;
  Metrics ukf_metrics;
  Metrics predict_metrics;
};

SimRun runSimulation(std::uint32_t seed, bool bias_state) {
  SimRun r;
  sim::SimulatorOptions o;
  o.seed = seed;
  r.recording = sim::simulateImu(o);
  r.imu = prepareImu(r.recording.raw, o.sensor);
  FilterParams p;  // the shipped, tuned noise model
  p.bias_state = bias_state;
  r.ukf = runFilter(r.imu, p, FilterMode::kUkf);
  r.predict = runFilter(r.imu, p, FilterMode::kPredict);
  r.ukf_metrics = *evaluate(r.ukf.asRotationLog(), r.recording.truth);
  r.predict_metrics = *evaluate(r.predict.asRotationLog(), r.recording.truth);
  return r;
}

TEST(Simulator, IsDeterministicAndInEse650Format) {
  const sim::SimulatedRecording a = sim::simulateImu({.seed = 3});
  const sim::SimulatedRecording b = sim::simulateImu({.seed = 3});
  ASSERT_EQ(a.raw.size(), b.raw.size());
  EXPECT_EQ(a.raw.counts[1234], b.raw.counts[1234]);
  for (const Vec6& c : a.raw.counts) {
    EXPECT_TRUE((c.array() >= 0).all() && (c.array() <= 1023).all());
    EXPECT_TRUE((c.array() == c.array().round()).all());
  }
  EXPECT_GT(a.raw.size(), 5000u);
}

TEST(Simulator, StaticStartIsDetectedAndGivesTheBias) {
  const sim::SimulatorOptions o;
  const sim::SimulatedRecording s = sim::simulateImu(o);
  const auto st = detectInitialStatic(s.raw);
  ASSERT_TRUE(st.has_value());
  // The simulated rest lasts 1.5 s; motion ramps in smoothly, so detection ends a little later.
  EXPECT_NEAR(st->t_end - st->t_start, o.static_s, 0.3);
  EXPECT_LT((st->mean_counts.tail<3>() - o.gyro_bias_counts).cwiseAbs().maxCoeff(), 0.2);
}

/// Stated bound: on the simulated 60 s of hand-held-like motion (2.5 rad/s peaks, 0.05 g
/// linear acceleration, ESE650 noise and quantisation) the UKF stays within 5 deg geodesic
/// mean and 2 deg roll/pitch RMS. (Gyro-only integration is not a useful yardstick here: the
/// simulated gyro has exactly the calibration the filter assumes.)
TEST(Simulator, UkfErrorStaysWithinStatedBound) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    for (bool bias : {false, true}) {
      const SimRun r = runSimulation(seed, bias);
      SCOPED_TRACE("seed " + std::to_string(seed) + (bias ? " bias state" : " 3-D"));
      EXPECT_LT(r.ukf_metrics.geodesic_mean_deg, 5.0);
      EXPECT_LT(r.ukf_metrics.roll_rms_deg, 2.0);
      EXPECT_LT(r.ukf_metrics.pitch_rms_deg, 2.0);
      EXPECT_EQ(r.ukf.numerical_resets, 0u);
    }
  }
}

/// NEES of the observable (tilt) part of the error: with the default noise model it must lie
/// in a consistent band, mean in [0.2, 5] for 2 degrees of freedom (the model is deliberately
/// conservative about linear acceleration, so it may sit below 2, never far above).
TEST(Simulator, TiltNeesIsConsistent) {
  const SimRun r = runSimulation(1, false);
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t k = 200; k < r.ukf.t.size(); ++k) {
    const Quat& q_est = r.ukf.q_world_body[k];
    const Vec3 e = boxminus(r.recording.truth.q_world_body[k], q_est);  // body frame
    const Vec3 up = q_est.conjugate() * Vec3::UnitZ();
    // Project error and covariance onto the tilt plane (normal to up in the body frame).
    Eigen::Matrix<double, 3, 2> B;
    B.col(0) = up.unitOrthogonal();
    B.col(1) = up.cross(B.col(0));
    const Eigen::Vector2d et = B.transpose() * e;
    const Eigen::Matrix2d Pt = B.transpose() * r.ukf.attitude_covariance[k] * B;
    sum += et.dot(Pt.ldlt().solve(et));
    ++n;
  }
  const double mean_nees = sum / static_cast<double>(n);
  EXPECT_GT(mean_nees, 0.2);
  EXPECT_LT(mean_nees, 5.0);
  RecordProperty("tilt_nees_mean", std::to_string(mean_nees));
}

}  // namespace
}  // namespace ukfpano
