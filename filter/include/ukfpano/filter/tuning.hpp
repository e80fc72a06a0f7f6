#pragma once
/// Q/R tuning against ground truth and leave-one-out evaluation.
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/evaluation.hpp"

namespace ukfpano {

/// A recording ready for repeated filtering: calibrated, fault-masked, lag known.
struct EvaluationSet {
  std::string name;
  PreparedImu imu;
  RotationLog vicon;
  double vicon_lag_s = 0.0;
};

/// Calibrates `set` with `calibration` and estimates its IMU-to-Vicon lag from the gyro and
/// Vicon angular speeds (not from any orientation estimate).
EvaluationSet prepareEvaluationSet(const TrainingSet& set, const Calibration& calibration);

/// Filters (and with Smoothing::kRts smooths) `set` in `mode` and evaluates it against its
/// Vicon at its lag. Contract: the Vicon log overlaps the recording (true of every prepared
/// training set).
Metrics evaluateSet(const EvaluationSet& set, const FilterParams& params, FilterMode mode,
                    Smoothing smoothing = Smoothing::kOff);

/// Objective minimised by tuning: mean over sets of (geodesic mean error + roll RMS + pitch
/// RMS), degrees, of the filtered or the smoothed estimate. Roll and pitch enter twice
/// because they are what the filter can correct.
double tuningObjective(std::span<const EvaluationSet> sets, const FilterParams& params,
                       Smoothing smoothing = Smoothing::kOff);

struct TuningOptions {
  int passes = 3;  ///< coordinate-descent sweeps; step factors 4, 2, sqrt(2)
  std::function<void(const std::string&)> progress;  ///< optional, one line per sweep
  /// What the objective scores: the filter's estimate or the smoothed one (`tune --smooth`).
  Smoothing smoothing = Smoothing::kOff;
};

struct TuningResult {
  FilterParams params;
  double objective = 0.0;
  int evaluations = 0;
};

/// Coordinate descent in log space over gyro_noise, bias_walk, accel_noise,
/// magnitude_tolerance and nis_gate, starting from `start` (bias_state as given).
TuningResult tuneFilter(std::span<const EvaluationSet> sets, const FilterParams& start,
                        const TuningOptions& options = {});

struct LeaveOneOutEntry {
  std::string name;
  Metrics ukf;       ///< filtered (causal)
  Metrics smoothed;  ///< the same forward pass smoothed (OrientationSmoother)
  Metrics predict;
  FilterParams params;
  double vicon_lag_s = 0.0;
};

/// For each set: calibration learned on the others, Q/R tuned on the others (for the filter or,
/// with options.smoothing, for the smoother), then the held-out set filtered and evaluated:
/// UKF, UKF smoothed with the same parameters, and prediction-only.
std::vector<LeaveOneOutEntry> leaveOneOut(std::span<const TrainingSet> sets,
                                          const FilterParams& start,
                                          const TuningOptions& options = {});

}  // namespace ukfpano
