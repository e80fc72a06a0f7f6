#include <numbers>
#include <optional>

#include "test_support.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/sim/imu_simulator.hpp"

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

/// Detected rest length minus the simulated 1.5 s (s). Measured 0.069 s (2026-12-15); 15 %
/// margin (was 0.3 s).
constexpr double kStaticLengthErrorS = 0.08;
/// Largest error of the gyro bias taken from the rest (counts). Measured 0.184 counts
/// (2026-12-15); the bound, unchanged, sits 9 % above it.
constexpr double kStaticBiasErrorCounts = 0.2;

TEST(Simulator, StaticStartIsDetectedAndGivesTheBias) {
  const sim::SimulatorOptions o;
  const sim::SimulatedRecording s = sim::simulateImu(o);
  const auto st = detectInitialStatic(s.raw);
  ASSERT_TRUE(st.has_value());
  // The simulated rest lasts 1.5 s; motion ramps in smoothly, so detection ends a little later.
  EXPECT_NEAR(st->t_end - st->t_start, o.static_s, kStaticLengthErrorS);
  EXPECT_LT((st->mean_counts.tail<3>() - o.gyro_bias_counts).cwiseAbs().maxCoeff(),
            kStaticBiasErrorCounts);
}

/// The panorama capture: a static start the filter initialises from, then per row the optical
/// axis holds the row's elevation through one full yaw turn in the row's direction, with a
/// small roll. Clean, it raises no fault; a stuck channel is found where it was injected.
TEST(Simulator, PanoramaCaptureTurnsFullCirclesAtTheRowElevations) {
  sim::SimulatorOptions o;
  o.motion = sim::Motion::kPanoramaCapture;
  const sim::SimulatedRecording s = sim::simulateImu(o);
  EXPECT_EQ(s.raw.counts[1234], sim::simulateImu(o).raw.counts[1234]);
  const std::vector<sim::CaptureRow> rows = sim::panoramaCaptureRows(o);
  ASSERT_EQ(rows.size(), o.capture.row_elevations_deg.size());
  EXPECT_NEAR(rows.back().t_turn_end_s + o.capture.pause_s, o.duration_s, 1e-9);

  const auto st = detectInitialStatic(s.raw);
  ASSERT_TRUE(st.has_value());
  EXPECT_GT(st->t_end - sim::kStartTimeS, o.static_s - 0.3);
  EXPECT_LT(st->t_end - sim::kStartTimeS, rows.front().t_change_s);

  const double deg = std::numbers::pi / 180.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    SCOPED_TRACE("row " + std::to_string(i));
    const sim::CaptureRow& row = rows[i];
    EXPECT_NEAR(row.elevation_rad, o.capture.row_elevations_deg[i] * deg, 1e-12);
    EXPECT_EQ(row.direction, i % 2 == 0 ? 1 : -1);
    double elevation_error_rad = 0.0;
    double turned_rad = 0.0;
    std::optional<double> azimuth_rad;
    for (std::size_t k = 0; k < s.truth.size(); ++k) {
      const double t = s.truth.t[k] - sim::kStartTimeS;
      if (t < row.t_turn_start_s || t > row.t_turn_end_s) continue;
      const Vec3 axis_world = s.truth.q_world_body[k] * Vec3::UnitX();
      elevation_error_rad =
          std::max(elevation_error_rad, std::abs(std::asin(axis_world.z()) - row.elevation_rad));
      const double a = std::atan2(axis_world.y(), axis_world.x());
      if (azimuth_rad) turned_rad += wrapAngle(a - *azimuth_rad);
      azimuth_rad = a;
    }
    // Hand jitter (0.6 deg peak per axis) moves the axis off the row and the turn's ends.
    EXPECT_LT(elevation_error_rad, 1.0 * deg);
    EXPECT_NEAR(turned_rad, row.direction * 2 * std::numbers::pi, 2.5 * deg);
  }
  double roll_rad = 0.0;
  for (const Quat& q : s.truth.q_world_body)
    roll_rad = std::max(roll_rad, std::abs(rollPitchYaw(q)[0]));
  EXPECT_LT(roll_rad, 5.0 * deg);  // the 3 deg slow roll plus jitter

  EXPECT_TRUE(prepareImu(s.raw, o.sensor).faults.empty());
  o.stuck_channels = {{.channel = kWy, .t_start_s = 10.0, .duration_s = 2.0, .count = 390}};
  const PreparedImu stuck = prepareImu(sim::simulateImu(o).raw, o.sensor);
  ASSERT_EQ(stuck.faults.size(), 1u);
  EXPECT_EQ(stuck.faults[0].channel, "wy");
  EXPECT_EQ(stuck.faults[0].kind, "flat_line");
  EXPECT_NEAR(stuck.faults[0].t_start - sim::kStartTimeS, 10.0, 0.012);
  EXPECT_NEAR(stuck.faults[0].t_end - stuck.faults[0].t_start, 2.0, 0.024);
}

struct SimCase {
  std::uint32_t seed;
  bool bias_state;
  double geodesic_mean_deg, roll_rms_deg, pitch_rms_deg;  ///< upper bounds
};
/// Bounds measured + 10-15 % (measured 2026-12-15, geodesic mean / roll RMS / pitch RMS in deg,
/// on the row's right). The earlier bounds were 5 / 2 / 2 deg for every case.
constexpr SimCase kSimCases[] = {
    {1, false, 1.75, 0.75, 0.53},  // 1.564 / 0.666 / 0.469
    {1, true, 0.89, 0.83, 0.59},   // 0.790 / 0.733 / 0.523
    {2, false, 0.75, 0.52, 0.36},  // 0.661 / 0.457 / 0.317
    {2, true, 1.2, 0.56, 0.42},    // 1.061 / 0.499 / 0.375
    {3, false, 0.64, 0.7, 0.42},   // 0.563 / 0.618 / 0.372
    {3, true, 0.78, 0.81, 0.47},   // 0.690 / 0.719 / 0.418
};

/// Stated bound: on the simulated 60 s of hand-held-like motion (2.5 rad/s peaks, 0.05 g
/// linear acceleration, ESE650 noise and quantisation) the UKF stays within the errors of
/// kSimCases (all under 2 deg geodesic mean and 1 deg roll/pitch RMS). (Gyro-only integration
/// is not a useful yardstick here: the simulated gyro has exactly the calibration the filter
/// assumes.)
TEST(Simulator, UkfErrorStaysWithinStatedBound) {
  for (const SimCase& c : kSimCases) {
    const SimRun r = runSimulation(c.seed, c.bias_state);
    SCOPED_TRACE("seed " + std::to_string(c.seed) + (c.bias_state ? " bias state" : " 3-D"));
    EXPECT_LT(r.ukf_metrics.geodesic_mean_deg, c.geodesic_mean_deg);
    EXPECT_LT(r.ukf_metrics.roll_rms_deg, c.roll_rms_deg);
    EXPECT_LT(r.ukf_metrics.pitch_rms_deg, c.pitch_rms_deg);
    EXPECT_EQ(r.ukf.numerical_resets, 0u);
  }
}

/// Band for the mean tilt NEES of seed 1. Measured 1.542 (2026-12-15); 12-13 % margin either way
/// (was [0.2, 5], the band a consistent filter must lie in).
constexpr double kMinTiltNees = 1.35;
constexpr double kMaxTiltNees = 1.75;

/// NEES of the observable (tilt) part of the error: with the default noise model it must lie
/// in a consistent band for 2 degrees of freedom (the model is deliberately conservative about
/// linear acceleration, so it may sit below 2, never far above); kMinTiltNees and kMaxTiltNees
/// hold it near its measured value.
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
  EXPECT_GT(mean_nees, kMinTiltNees);
  EXPECT_LT(mean_nees, kMaxTiltNees);
  RecordProperty("tilt_nees_mean", std::to_string(mean_nees));
}

}  // namespace
}  // namespace ukfpano
