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

/// Leave-one-out UKF errors of sets 1-9, bounds measured + 10-15 % (measured 2026-12-22, in
/// deg, geodesic mean / roll RMS / pitch RMS, on the row's right). Issue 2's targets were
/// 8 / 2 / 2 deg per set.
constexpr SetBounds kLeaveOneOutBounds[9] = {
    {0.59, 0.33, 0.44},  // set 1: 0.519 / 0.285 / 0.386
    {1.28, 0.41, 0.46},  // set 2: 1.139 / 0.359 / 0.405
    {0.99, 0.66, 0.64},  // set 3: 0.891 / 0.589 / 0.567
    {7.3, 0.88, 0.77},   // set 4: 6.528 / 0.782 / 0.676
    {2.1, 1.17, 1.23},   // set 5: 1.868 / 1.039 / 1.096
    {0.98, 1.04, 0.65},  // set 6: 0.873 / 0.926 / 0.573
    {1.02, 0.66, 0.52},  // set 7: 0.908 / 0.583 / 0.464
    {0.74, 0.45, 0.45},  // set 8: 0.656 / 0.399 / 0.402
    {2.2, 0.77, 0.47},   // set 9: 1.947 / 0.678 / 0.418
};
/// Mean over the nine sets of the leave-one-out geodesic mean error (deg). Measured 1.703 deg
/// (2026-12-22); 10 % margin (issue 2's target was 3.5 deg).
constexpr double kLeaveOneOutMeanDeg = 1.87;

/// The same forward passes smoothed (OrientationSmoother, same Q/R), bounds measured + 10-15 %
/// (measured 2026-12-22, geodesic mean / roll RMS / pitch RMS in deg, on the row's right).
/// Issue 18's targets: worst roll/pitch RMS <= 1.0 deg (met: set 5's roll, 0.858) and mean
/// <= 1.6 deg (missed, 1.630: heading, which gravity cannot observe, dominates it, most of it
/// lost in the spans where all three gyro channels drop out; docs/filter.md#smoothing).
constexpr SetBounds kSmoothedLeaveOneOutBounds[9] = {
    {0.54, 0.27, 0.32},  // set 1: 0.478 / 0.237 / 0.278
    {1.22, 0.29, 0.37},  // set 2: 1.087 / 0.250 / 0.323
    {0.96, 0.64, 0.61},  // set 3: 0.857 / 0.573 / 0.547
    {7.2, 0.69, 0.56},   // set 4: 6.494 / 0.610 / 0.495
    {1.9, 0.96, 0.77},   // set 5: 1.690 / 0.858 / 0.681
    {0.91, 0.95, 0.63},  // set 6: 0.812 / 0.849 / 0.560
    {0.96, 0.55, 0.46},  // set 7: 0.852 / 0.488 / 0.407
    {0.63, 0.31, 0.30},  // set 8: 0.556 / 0.273 / 0.264
    {2.05, 0.33, 0.33},  // set 9: 1.840 / 0.293 / 0.294
};
/// Mean of the smoothed leave-one-out geodesic mean errors (deg). Measured 1.630 deg
/// (2026-12-22); 10 % margin.
constexpr double kSmoothedLeaveOneOutMeanDeg = 1.79;
/// Issue 18's target on every set's smoothed roll and pitch RMS (deg).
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
/// the magnitude of the estimated Vicon lag (s, found on a 0.5 ms grid). Measured 2026-12-15
/// with fault_rate_noise 1.0 (on the row's right; with 0.2, since 2026-12-22, every set stays
/// within them); error bounds measured + 10-15 %, lag bounds measured + 10-15 % or
/// + 1 ms (two grid steps), whichever is more. The earlier bounds were 8 deg and 50 ms.
struct ShippedBounds {
  double geodesic_mean_deg, abs_lag_s;
};
constexpr ShippedBounds kShippedBounds[9] = {
    {0.57, 0.031},   // set 1: 0.507 deg, lag 27.5 ms
    {1.35, 0.026},   // set 2: 1.209 deg, lag 23.0 ms
    {1.04, 0.001},   // set 3: 0.925 deg, lag 0.0 ms
    {7.8, 0.009},    // set 4: 6.969 deg, lag 8.0 ms
    {2.0, 0.011},    // set 5: 1.766 deg, lag 9.5 ms
    {0.98, 0.0015},  // set 6: 0.871 deg, lag 0.5 ms
    {1.04, 0.006},   // set 7: 0.922 deg, lag 5.0 ms
    {0.81, 0.004},   // set 8: 0.722 deg, lag 3.0 ms
    {2.35, 0.0065},  // set 9: 2.087 deg, lag 5.5 ms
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
    0.095,  // x: ratio 0.9157 (0.0843 off)
    0.06,   // y: ratio 0.9466 (0.0534 off)
    0.04,   // z: ratio 1.0358 (0.0358 off)
};
/// Gyro cross-axis terms as a fraction of the row's diagonal term, bounds on |g(i,j) / g(i,i)|.
/// Measured 2026-12-15: 0.0082 0.0154 / 0.0106 0.0056 / 0.0092 0.0033 (off-diagonal, row by
/// row); 10-18 % margin (rounded). The earlier bound was 0.05 for every term.
constexpr double kGyroCrossAxis[3][3] = {
    {0.0, 0.0092, 0.017},
    {0.012, 0.0, 0.0064},
    {0.0104, 0.0037, 0.0},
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
