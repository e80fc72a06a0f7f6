#include "test_support.hpp"
#include "ukfpano/filter/faults.hpp"
#include "ukfpano/filter/tuning.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"

namespace ukfpano {
namespace {

std::vector<TrainingSet> loadTrainingSets() {
  std::vector<TrainingSet> sets;
  for (int n = 1; n <= 9; ++n) {
    io::ViconLog v = io::loadVicon(test::viconFile(n));
    detectViconFaults(v.rotations, v.matrices);
    sets.push_back({"set" + std::to_string(n), io::loadEse650Imu(test::imuFile(n)), v.rotations});
  }
  return sets;
}

#define REQUIRE_ALL_SETS()                    \
  for (int n = 1; n <= 9; ++n) {              \
    UKFPANO_REQUIRE_DATA(test::imuFile(n));   \
    UKFPANO_REQUIRE_DATA(test::viconFile(n)); \
  }

/// The accuracy target of issue 2, leave-one-out: each set filtered with calibration and Q/R
/// learned without it. Deterministic (no randomness anywhere in learning or filtering).
TEST(RealData, LeaveOneOutAccuracyMeetsTargets) {
  REQUIRE_ALL_SETS();
  const std::vector<TrainingSet> sets = loadTrainingSets();
  const auto loo = leaveOneOut(sets, FilterParams{});
  double sum = 0, predict_sum = 0;
  for (const LeaveOneOutEntry& e : loo) {
    SCOPED_TRACE(e.name);
    EXPECT_LE(e.ukf.geodesic_mean_deg, 8.0);
    EXPECT_LE(e.ukf.roll_rms_deg, 2.0);
    EXPECT_LE(e.ukf.pitch_rms_deg, 2.0);
    sum += e.ukf.geodesic_mean_deg;
    predict_sum += e.predict.geodesic_mean_deg;
    RecordProperty(e.name + "_geodesic_mean_deg", std::to_string(e.ukf.geodesic_mean_deg));
  }
  const double mean = sum / static_cast<double>(loo.size());
  EXPECT_LE(mean, 3.5);
  EXPECT_LT(mean, predict_sum / static_cast<double>(loo.size()));  // the UKF beats gyro only
  RecordProperty("loo_geodesic_mean_deg", std::to_string(mean));
}

/// Shipped defaults (learned on all of 1-9) on the training sets themselves.
TEST(RealData, ShippedDefaultsTrackEverySet) {
  REQUIRE_ALL_SETS();
  const Calibration cal = Calibration::shipped();
  const FilterParams params;  // shipped
  for (const TrainingSet& s : loadTrainingSets()) {
    const EvaluationSet e = prepareEvaluationSet(s, cal);
    const Metrics m = evaluateSet(e, params, FilterMode::kUkf);
    EXPECT_LT(m.geodesic_mean_deg, 8.0) << s.name;
    EXPECT_LT(std::abs(e.vicon_lag_s), 0.05) << s.name;
  }
}

TEST(RealData, LearnedCalibrationIsPhysical) {
  REQUIRE_ALL_SETS();
  const std::vector<TrainingSet> sets = loadTrainingSets();
  const Calibration c = learnCalibration(sets);
  const Calibration d = Calibration::datasheet();
  // Same signs as the datasheet (Ax, Ay negated), sensitivities within 15 %, small cross-axis.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c.accel_matrix(i, i) / d.accel_matrix(i, i), 1.0, 0.15) << i;
    EXPECT_NEAR(c.gyro_matrix(i, i) / d.gyro_matrix(i, i), 1.0, 0.15) << i;
    for (int j = 0; j < 3; ++j)
      if (i != j) {
        EXPECT_LT(std::abs(c.gyro_matrix(i, j)), 0.05 * std::abs(c.gyro_matrix(i, i)));
      }
  }
}

}  // namespace
}  // namespace ukfpano
