#pragma once
/// `ukfpano bench estimate`: UKF (3-D and 6-D state), UKF + RTS smoother (filter and backward
/// pass together) and gyro-only prediction throughput on one core, on a simulated recording
/// and optionally the ESE650 sets. Figures, never tests.
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>

namespace ukfpano::bench {

struct EstimateBenchOptions {
  double samples = 1e7;  ///< length of the simulated recording
  /// The smoothed variants keep the whole forward pass (OrientationSmoother::bytesPerSample):
  /// they time the first this many samples of it (1e6: 0.5 GB with the 3-D state, 1.2 GB
  /// with the 6-D one).
  double smooth_samples = 1e6;
  int repeats = 3;               ///< timed runs after one warm-up
  std::filesystem::path ese650;  ///< dataset folder (ese650/): also time imuRaw1-13
  /// Also time this recording (io::loadPreparedImu, shipped calibration), every variant on the
  /// whole of it, and its preparation alone (variant "prepare"): the input
  /// `bench/python_estimate.py` gives the Python module too.
  std::filesystem::path imu;
};

/// The report (benchmark, workload, machine, results[]); `row` is called with each entry of
/// results[] as it completes.
nlohmann::json estimateBenchmark(const EstimateBenchOptions& options,
                                 const std::function<void(const nlohmann::json& row)>& row = {});

}  // namespace ukfpano::bench
