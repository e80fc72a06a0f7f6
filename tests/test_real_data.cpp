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

/// Upper bounds on one set's errors against Vicon (deg).
struct SetBounds {
  double geodesic_mean, roll_rms, pitch_rms;
};

/// Leave-one-out UKF errors of sets 1-9, bounds measured + 10-15 % (measured 2026-12-22, the
/// gyro integrated by the trapezoid rule, in deg, geodesic mean / roll RMS / pitch RMS, on the
/// row's right). Issue 2's targets were 8 / 2 / 2 deg per set.
constexpr SetBounds kLeaveOneOutBounds[9] = {
    {0.56, 0.31, 0.41},  // set 1: 0.494 / 0.271 / 0.366
    {1.26, 0.38, 0.43},  // set 2: 1.117 / 0.339 / 0.378
    {0.84, 0.58, 0.60},  // set 3: 0.746 / 0.516 / 0.533
    {7.3, 0.89, 0.76},   // set 4: 6.505 / 0.788 / 0.675
    {2.1, 1.20, 1.26},   // set 5: 1.866 / 1.065 / 1.117
    {0.83, 0.87, 0.61},  // set 6: 0.737 / 0.775 / 0.536
    {0.97, 0.60, 0.45},  // set 7: 0.859 / 0.529 / 0.401
    {0.72, 0.45, 0.45},  // set 8: 0.635 / 0.394 / 0.396
    {2.25, 0.77, 0.47},  // set 9: 1.992 / 0.682 / 0.415
};
/// Mean over the nine sets of the leave-one-out geodesic mean error (deg). Measured 1.661 deg
/// (2026-12-22); 10 % margin (issue 2's target was 3.5 deg).
constexpr double kLeaveOneOutMeanDeg = 1.83;

/// The same forward passes smoothed (OrientationSmoother, same Q/R), bounds measured + 10-15 %
/// (measured 2026-12-22, geodesic mean / roll RMS / pitch RMS in deg, on the row's right).
constexpr SetBounds kSmoothedLeaveOneOutBounds[9] = {
    {0.53, 0.27, 0.31},  // set 1: 0.465 / 0.238 / 0.274
    {1.20, 0.27, 0.34},  // set 2: 1.069 / 0.238 / 0.301
    {0.78, 0.55, 0.55},  // set 3: 0.688 / 0.486 / 0.482
    {7.25, 0.65, 0.55},  // set 4: 6.468 / 0.579 / 0.488
    {1.89, 1.01, 0.78},  // set 5: 1.681 / 0.894 / 0.693
    {0.75, 0.77, 0.59},  // set 6: 0.665 / 0.687 / 0.519
    {0.88, 0.44, 0.32},  // set 7: 0.781 / 0.388 / 0.284
    {0.60, 0.30, 0.29},  // set 8: 0.527 / 0.262 / 0.258
    {2.15, 0.33, 0.33},  // set 9: 1.884 / 0.293 / 0.293
};
/// Issue 18's target on the mean of the smoothed leave-one-out geodesic mean errors (deg),
/// asserted as written: measured 1.581 deg (2026-12-22; 1.630 before the trapezoid rule).
/// Heading, which gravity cannot observe, is most of it, and most of that is lost in the spans
/// where all three gyro channels drop out (docs/filter.md#smoothing).
constexpr double kSmoothedLeaveOneOutMeanDeg = 1.6;
/// Issue 18's target on every set's smoothed roll and pitch RMS (deg): measured 0.894 (set 5's
/// roll, 2026-12-22).
constexpr double kSmoothedWorstRollPitchDeg = 1.0;

/// Issue 2's accuracy test, leave-one-out: each set filtered with calibration and Q/R learned
/// without it. Deterministic (no randomness anywhere in learning or filtering).
TEST(RealData, LeaveOneOutAccuracyMeetsTargets) {
  REQUIRE_ALL_SETS();
  const std::vector<TrainingSet> sets = loadTrainingSets();
  const auto loo = leaveOneOut(sets, FilterParams{});
  ASSERT_EQ(loo.size(), std::size(kLeaveOneOutBounds));
  double sum = 0, predict_sum = 0, smoothed_sum = 0;
  for (std::size_t i = 0; i < loo.size(); ++i) {
    const LeaveOneOutEntry& e = loo[i];
    const SetBounds& bound = kLeaveOneOutBounds[i];
    SCOPED_TRACE(e.name);
    EXPECT_LE(e.ukf.geodesic_mean_deg, bound.geodesic_mean);
    EXPECT_LE(e.ukf.roll_rms_deg, bound.roll_rms);
    EXPECT_LE(e.ukf.pitch_rms_deg, bound.pitch_rms);
    sum += e.ukf.geodesic_mean_deg;
    predict_sum += e.predict.geodesic_mean_deg;
    RecordProperty(e.name + "_geodesic_mean_deg", std::to_string(e.ukf.geodesic_mean_deg));
    // Smoothed: within its bounds, and no set worse than filtered (the heading, which gravity
    // cannot observe, is left as the filter had it; tilt is what improves).
    const SetBounds& smoothed_bound = kSmoothedLeaveOneOutBounds[i];
    EXPECT_LE(e.smoothed.geodesic_mean_deg, smoothed_bound.geodesic_mean);
    EXPECT_LE(e.smoothed.roll_rms_deg, smoothed_bound.roll_rms);
    EXPECT_LE(e.smoothed.pitch_rms_deg, smoothed_bound.pitch_rms);
    EXPECT_LE(std::max(e.smoothed.roll_rms_deg, e.smoothed.pitch_rms_deg),
              kSmoothedWorstRollPitchDeg);
    EXPECT_LT(e.smoothed.geodesic_mean_deg, e.ukf.geodesic_mean_deg);
    EXPECT_LT(e.smoothed.tilt_mean_deg, e.ukf.tilt_mean_deg);
    EXPECT_LT(e.smoothed.roll_rms_deg + e.smoothed.pitch_rms_deg,
              e.ukf.roll_rms_deg + e.ukf.pitch_rms_deg);
    smoothed_sum += e.smoothed.geodesic_mean_deg;
    RecordProperty(e.name + "_smoothed_geodesic_mean_deg",
                   std::to_string(e.smoothed.geodesic_mean_deg));
  }
  const double mean = sum / static_cast<double>(loo.size());
  EXPECT_LE(mean, kLeaveOneOutMeanDeg);
  EXPECT_LT(mean, predict_sum / static_cast<double>(loo.size()));  // the UKF beats gyro only
  RecordProperty("loo_geodesic_mean_deg", std::to_string(mean));
  const double smoothed_mean = smoothed_sum / static_cast<double>(loo.size());
  EXPECT_LE(smoothed_mean, kSmoothedLeaveOneOutMeanDeg);
  RecordProperty("loo_smoothed_geodesic_mean_deg", std::to_string(smoothed_mean));
}

/// Shipped defaults on sets 1-9: upper bounds on the UKF's geodesic mean error (deg) and on
/// the magnitude of the estimated Vicon lag (s, found on a 0.5 ms grid). Measured 2026-12-22
/// (the trapezoid rule, calibration and Q/R learned with it; on the row's right); error bounds
/// measured + 10-15 %, lag bounds measured + 10-15 % or + 1 ms (two grid steps), whichever is
/// more. The earlier bounds were 8 deg and 50 ms.
struct ShippedBounds {
  double geodesic_mean_deg, abs_lag_s;
};
constexpr ShippedBounds kShippedBounds[9] = {
    {0.53, 0.031},   // set 1: 0.475 deg, lag 27.5 ms
    {1.25, 0.026},   // set 2: 1.113 deg, lag 23.0 ms
    {0.90, 0.001},   // set 3: 0.798 deg, lag 0.0 ms
    {7.3, 0.009},    // set 4: 6.506 deg, lag 8.0 ms
    {1.95, 0.011},   // set 5: 1.728 deg, lag 9.5 ms
    {0.82, 0.0015},  // set 6: 0.733 deg, lag 0.5 ms
    {0.97, 0.006},   // set 7: 0.861 deg, lag 5.0 ms
    {0.69, 0.004},   // set 8: 0.613 deg, lag 3.0 ms
    {2.2, 0.0065},   // set 9: 1.977 deg, lag 5.5 ms
};

/// Shipped defaults (learned on all of 1-9) on the training sets themselves.
TEST(RealData, ShippedDefaultsTrackEverySet) {
  REQUIRE_ALL_SETS();
  const Calibration cal = Calibration::shipped();
  const FilterParams params;  // shipped
  const std::vector<TrainingSet> sets = loadTrainingSets();
  ASSERT_EQ(sets.size(), std::size(kShippedBounds));
  for (std::size_t i = 0; i < sets.size(); ++i) {
    const TrainingSet& s = sets[i];
    const EvaluationSet e = prepareEvaluationSet(s, cal);
    const Metrics m = evaluateSet(e, params, FilterMode::kUkf);
    EXPECT_LT(m.geodesic_mean_deg, kShippedBounds[i].geodesic_mean_deg) << s.name;
    EXPECT_LT(std::abs(e.vicon_lag_s), kShippedBounds[i].abs_lag_s) << s.name;
  }
}

/// Learned sensitivity / datasheet sensitivity, per axis: bounds on |ratio - 1|. Measured
/// 2026-12-15 (on the right); 10-18 % margin (rounded). The earlier bound was 0.15 (15 %).
constexpr double kAccelSensitivityDeviation[3] = {
    0.025,  // x: ratio 0.9779 (0.0221 off)
    0.019,  // y: ratio 0.9827 (0.0173 off)
    0.015,  // z: ratio 0.9864 (0.0136 off)
};
constexpr double kGyroSensitivityDeviation[3] = {
    0.095,  // x: ratio 0.9153 (0.0847 off; 0.9157 before the trapezoid rule, 2026-12-22)
    0.06,   // y: ratio 0.9476 (0.0524 off; 0.9466)
    0.04,   // z: ratio 1.0361 (0.0361 off; 1.0358)
};
/// Gyro cross-axis terms as a fraction of the row's diagonal term, bounds on |g(i,j) / g(i,i)|.
/// Measured 2026-12-22 (the trapezoid rule in the fit): 0.0098 0.0159 / 0.0094 0.0052 / 0.0093
/// 0.0035 (off-diagonal, row by row); 10-18 % margin (rounded). The earlier bound was 0.05 for
/// every term.
constexpr double kGyroCrossAxis[3][3] = {
    {0.0, 0.0112, 0.0176},
    {0.0106, 0.0, 0.0060},
    {0.0104, 0.0040, 0.0},
};

TEST(RealData, LearnedCalibrationIsPhysical) {
  REQUIRE_ALL_SETS();
  const std::vector<TrainingSet> sets = loadTrainingSets();
  const Calibration c = learnCalibration(sets);
  const Calibration d = Calibration::datasheet();
  // Same signs as the datasheet (Ax, Ay negated), sensitivities near it, small cross-axis.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c.accel_matrix(i, i) / d.accel_matrix(i, i), 1.0, kAccelSensitivityDeviation[i])
        << i;
    EXPECT_NEAR(c.gyro_matrix(i, i) / d.gyro_matrix(i, i), 1.0, kGyroSensitivityDeviation[i]) << i;
    for (int j = 0; j < 3; ++j)
      if (i != j) {
        EXPECT_LT(std::abs(c.gyro_matrix(i, j)),
                  kGyroCrossAxis[i][j] * std::abs(c.gyro_matrix(i, i)))
            << i << "," << j;
      }
  }
}

}  // namespace
}  // namespace ukfpano
