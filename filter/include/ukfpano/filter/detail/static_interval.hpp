#pragma once
/// Detection of the initial static interval of a recording, whose mean gives the gyro bias
/// and the initial attitude. Its length is found from the data, not assumed.
#include <optional>

#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano {

struct StaticOptions {
  double gyro_tolerance_counts = 4.0;   ///< ~6 sigma of the gyro's rest noise (0.6 counts)
  double accel_tolerance_counts = 4.0;  ///< ~0.04 g with the datasheet scale
  int consecutive_outliers = 3;         ///< motion starts after this many outlying samples
  double min_duration_s = 0.3;
};

struct StaticInterval {
  std::size_t first = 0;
  std::size_t count = 0;
  double t_start = 0.0;
  double t_end = 0.0;
  Vec6 mean_counts = Vec6::Zero();
  Vec6 stddev_counts = Vec6::Zero();
};

/// The longest prefix in which every channel stays within its tolerance of the running mean,
/// ending where `consecutive_outliers` samples in a row leave it. nullopt if that prefix is
/// shorter than min_duration_s (the recording starts in motion).
std::optional<StaticInterval> detectInitialStatic(const RawImuLog& log,
                                                  const StaticOptions& options = {});

}  // namespace ukfpano
