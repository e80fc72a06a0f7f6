#include "test_support.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/orientation_filter.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/sim/imu_simulator.hpp"

namespace ukfpano {
namespace {

using test::IsNear;

/// Geodesic mean error of the streaming filter against the simulated truth (seed 7). Measured
/// 0.424 deg (2026-12-22, the simulator's gyro sampling the rate at each stamp; 0.434 deg with an
/// integrating gyro); 15 % margin (was 5 deg). Each interval at its end rate instead of the
/// trapezoid rule misses it.
constexpr double kStreamingGeodesicMeanDeg = 0.5;

/// The streaming filter on the simulated recording, sample by sample in calibrated units,
/// with no static-interval or fault preprocessing, against the truth (the batch path, with its
/// static-start initialisation, is held to its own measured bounds in test_simulator).
TEST(OrientationFilter, StreamingSamplesTrackTheSimulatedTruth) {
  const sim::SimulatorOptions o{.seed = 7};
  const sim::SimulatedRecording recording = sim::simulateImu(o);
  const PreparedImu imu = prepareImu(recording.raw, o.sensor);  // units only; faults unused here
  OrientationFilter filter(FilterParams{});
  RotationLog estimate;
  for (const ImuSample& s : imu.samples) {
    const OrientationEstimate e = filter.update(s.t, s.gyro_rad_s, s.accel_g);
    ASSERT_NE(e.step, StepKind::kSkipped);
    EXPECT_NEAR(e.q_world_body.norm(), 1.0, 1e-9);
    estimate.t.push_back(e.t);
    estimate.q_world_body.push_back(e.q_world_body);
    estimate.valid.push_back(true);
  }
  const Metrics m = *evaluate(estimate, recording.truth);
  EXPECT_LT(m.geodesic_mean_deg, kStreamingGeodesicMeanDeg);
  EXPECT_GT(filter.updates(), imu.samples.size() / 2);
  EXPECT_EQ(filter.resets(), 0u);
}

/// FilterParams{} is the shipped JSON file, field by field, and the file holds exactly the
/// fields of kFilterParamFields (nothing the generator would embed unread).
TEST(OrientationFilter, DefaultParametersAreTheShippedJson) {
  const nlohmann::json file =
      io::readJsonFile(std::filesystem::path(UKFPANO_SOURCE_DIR) / "data/filter_params.json");
  const FilterParams json = io::filterParamsFromJson(file, "data/filter_params.json");
  const FilterParams defaults;
  EXPECT_EQ(file.size(), kFilterParamFields.size());
  for (const FilterParamField& f : kFilterParamFields) {
    SCOPED_TRACE(f.key);
    EXPECT_TRUE(file.contains(f.key));
    if (f.flag)
      EXPECT_EQ(defaults.*f.flag, json.*f.flag);
    else
      EXPECT_EQ(defaults.*f.number, json.*f.number);
  }
}

TEST(OrientationFilter, FirstSampleGivesRollAndPitchFromGravity) {
  OrientationFilter filter;
  EXPECT_FALSE(filter.initialized());
  const Quat q = fromRollPitchYaw(0.3, -0.2, 0.0);
  const Vec3 up_in_body = q.conjugate() * Vec3::UnitZ();
  const OrientationEstimate e = filter.update(10.0, Vec3::Zero(), up_in_body);
  EXPECT_EQ(e.step, StepKind::kInitialised);
  EXPECT_TRUE(filter.initialized());
  EXPECT_TRUE(IsNear(e.q_world_body, q, test::tol::kRoundOff));  // measured 5.6e-17 rad
  EXPECT_DOUBLE_EQ(e.t, 10.0);
}

TEST(OrientationFilter, CovarianceStaysSymmetricPositiveDefiniteAndGrowsWithoutUpdates) {
  FilterParams p;
  OrientationFilter filter(p);
  filter.initialize(0.0, Quat::Identity());
  double trace = filter.estimate().attitude_covariance.trace();
  for (int k = 1; k <= 100; ++k) {
    // Free fall: no correction, so the uncertainty can only grow.
    const OrientationEstimate e = filter.update(0.01 * k, Vec3(0.1, 0.0, 0.0), Vec3::Zero());
    EXPECT_EQ(e.step, StepKind::kPredicted);
    const Mat3& P = e.attitude_covariance;
    EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(Eigen::LLT<Mat3>(P).info(), Eigen::Success);
    EXPECT_GT(P.trace(), trace);
    trace = P.trace();
  }
  EXPECT_EQ(filter.rejected(), 100u);
  // 1 s at 0.1 rad/s about x. The sigma-point mean differs from the central path only at second
  // order in the spread of a bias state (~2e-6 rad with bias sigma 0.01 rad/s); the shipped
  // filter has none, and follows it to round-off (measured 2.8e-17 rad, 2026-12-15; was 1e-5).
  EXPECT_TRUE(
      IsNear(filter.estimate().q_world_body, expMap(Vec3(0.1, 0, 0)), test::tol::kRoundOff));
}

TEST(OrientationFilter, RefusesNonFiniteInputAndTimeGoingBackwards) {
  OrientationFilter filter;
  filter.initialize(1.0, Quat::Identity());
  filter.update(1.01, Vec3(0.2, 0, 0), Vec3::UnitZ());
  const OrientationEstimate before = filter.estimate();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* name;
    double t;
    Vec3 gyro, accel;
  };
  const Case cases[] = {
      {"nan time", nan, Vec3::Zero(), Vec3::UnitZ()},
      {"inf gyro", 1.02, Vec3(inf, 0, 0), Vec3::UnitZ()},
      {"nan accel", 1.02, Vec3::Zero(), Vec3(0, nan, 1)},
      {"time backwards", 1.00, Vec3::Zero(), Vec3::UnitZ()},
  };
  for (const Case& c : cases) {
    const OrientationEstimate e = filter.update(c.t, c.gyro, c.accel);
    EXPECT_EQ(e.step, StepKind::kSkipped) << c.name;
    EXPECT_EQ(e.t, before.t) << c.name;
    EXPECT_TRUE(IsNear(e.q_world_body, before.q_world_body, 0.0)) << c.name;
  }
  EXPECT_EQ(filter.skipped(), std::size(cases));
  // A repeated time is a valid sample: dt = 0 predicts nothing and still corrects.
  EXPECT_EQ(filter.update(1.01, Vec3(5, 5, 5), Vec3::UnitZ()).step, StepKind::kUpdated);
}

TEST(OrientationFilter, StuckGyroAxisIsPropagatedAtZeroRate) {
  OrientationFilter filter;
  filter.initialize(0.0, Quat::Identity());
  const std::uint8_t wz_stuck = 1u << kWz;
  for (int k = 1; k <= 50; ++k) filter.update(0.01 * k, Vec3(0, 0, 3.0), Vec3::UnitZ(), wz_stuck);
  // Measured exactly 0 (2026-12-15; was 1e-6).
  EXPECT_TRUE(IsNear(filter.estimate().q_world_body, Quat::Identity(), test::tol::kRoundOff));
  // The stuck axis' uncertainty grows with fault_rate_noise as a random walk over the 0.5 s,
  // which gravity along z never corrects, far beyond the healthy (corrected) ones.
  const FilterParams p;
  const Mat3& P = filter.estimate().attitude_covariance;
  EXPECT_NEAR(P(2, 2),
              p.initial_attitude_sigma * p.initial_attitude_sigma +
                  p.fault_rate_noise * p.fault_rate_noise * 0.5,
              1e-9);
  EXPECT_GT(P(2, 2), 50 * P(0, 0));
}

TEST(OrientationFilter, PredictModeIntegratesTheGyroExactly) {
  OrientationFilter filter({}, FilterMode::kPredict);
  filter.initialize(0.0, Quat::Identity());
  const Vec3 w(0.4, -0.3, 0.2);
  for (int k = 1; k <= 100; ++k) filter.update(0.01 * k, w, Vec3(1, 0, 0));
  EXPECT_TRUE(IsNear(filter.estimate().q_world_body, expMap(w * 1.0), 1e-12));
  EXPECT_EQ(filter.updates(), 0u);
}

/// The gyro samples the rate at its stamps: each interval turns by the mean of its two samples
/// (the trapezoid rule), exact for a rate ramping about a fixed axis. The rate at the
/// interval's end alone would turn 1.01 rad here instead of 1.
TEST(OrientationFilter, TurnsEachIntervalByTheMeanOfItsTwoGyroSamples) {
  OrientationFilter filter({}, FilterMode::kPredict);
  filter.update(0.0, Vec3::Zero(), Vec3::UnitZ());  // the first sample starts the first interval
  const Quat q0 = filter.estimate().q_world_body;
  const Vec3 axis = Vec3(1.0, -2.0, 0.5).normalized();
  constexpr double kRampRadS2 = 2.0;  // turned: kRampRadS2 t^2 / 2 = 1 rad at t = 1 s
  for (int k = 1; k <= 100; ++k)
    filter.update(0.01 * k, axis * (kRampRadS2 * 0.01 * k), Vec3::UnitZ());
  EXPECT_TRUE(IsNear(filter.estimate().q_world_body, q0 * expMap(axis * 1.0), 1e-12));
}

/// An interval is stuck on an axis when either of its samples is: the first good sample after a
/// fault does not turn the interval that starts on the stuck reading.
TEST(OrientationFilter, IntervalWithAStuckEndIsPropagatedAtZeroRate) {
  OrientationFilter filter({}, FilterMode::kPredict);
  const Vec3 w(0.0, 0.0, 3.0);
  filter.update(0.0, w, Vec3::UnitZ());
  const Quat q0 = filter.estimate().q_world_body;
  for (int k = 1; k <= 50; ++k)
    filter.update(0.01 * k, w, Vec3::UnitZ(), k <= 25 ? std::uint8_t(1u << kWz) : 0);
  // Intervals 0-1 ... 25-26 are stuck; 26-27 ... 49-50 turn: 24 x 0.01 s x 3 rad/s.
  EXPECT_TRUE(IsNear(filter.estimate().q_world_body, q0 * expMap(w * 0.24), 1e-12));
}

}  // namespace
}  // namespace ukfpano
