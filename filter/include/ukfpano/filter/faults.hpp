#pragma once
/// Detection of the sensor faults found in real recordings (nothing in the files marks them):
/// IMU channels stuck near a constant that is not their rest value, Vicon frames that are NaN
/// (tracking lost) or not rotations, and isolated Vicon frames far from both neighbours
/// (marker swaps).
#include <vector>

#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano {

struct FlatLineOptions {
  /// A stuck channel dithers by at most this many counts (the ESE650 gyro fault toggles 1 LSB).
  double band_counts = 1.0;
  double min_duration_s = 0.3;
  /// A gyro run this far from the rest value is a fault: a real rotation is never that steady.
  double gyro_min_offset_counts = 3.0;
  /// An accelerometer channel is legitimately constant while the body is still (tilted or not)
  /// and, for a while, while it turns about that channel's axis. So an accel run is a fault
  /// only if it is exactly constant for accel_min_duration_s while the working gyro channels
  /// show rotation on accel_moving_fraction of its samples.
  double accel_band_counts = 0.0;
  double accel_min_duration_s = 1.0;
  double accel_moving_fraction = 0.5;
  double moving_gyro_counts = 10.0;  ///< |gyro - rest| that counts as rotating (~10 deg/s)
};

/// Marks stuck channels. `rest_counts` is the static-interval mean. Writes one bit per faulty
/// channel and sample into `mask` (resized to the log) and returns the intervals.
std::vector<FaultInterval> detectImuFlatLines(const RawImuLog& log, const Vec6& rest_counts,
                                              ChannelFaultMask& mask,
                                              const FlatLineOptions& options = {});

struct ViconFaultOptions {
  double jump_threshold_rad = 0.14;   ///< 8 deg in one 10 ms frame: 800 deg/s, not a motion
  std::size_t max_swap_frames = 100;  ///< longest swapped run that is still marked (1 s)
  double max_orthonormality_error = 1e-3;
};

/// Sets `valid[i] = false` for NaN frames, non-rotations and swapped runs (a step of more
/// than jump_threshold_rad away and, within max_swap_frames, back), and returns the
/// fault intervals (runs of consecutive frames of the same kind merged).
std::vector<FaultInterval> detectViconFaults(RotationLog& vicon, const std::vector<Mat3>& matrices,
                                             const ViconFaultOptions& options = {});

}  // namespace ukfpano
