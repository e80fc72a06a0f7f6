#pragma once
/// Time series shared by loaders, calibration, the filter and evaluation.
/// Times are seconds on the recording's own clock (Unix seconds for ESE650 files).
#include <cstdint>
#include <string>
#include <vector>

#include "ukfpano/filter/quaternion.hpp"

namespace ukfpano {

using Vec6 = Eigen::Matrix<double, 6, 1>;

/// Channel order of RawImuLog::counts. ESE650 files store `Ax Ay Az Wz Wx Wy`; loaders reorder.
enum Channel : int { kAx = 0, kAy, kAz, kWx, kWy, kWz, kChannelCount };
const char* channelName(int channel);

/// Raw 10-bit A/D counts (as doubles), one column per sample, strictly increasing t.
struct RawImuLog {
  std::vector<double> t;
  std::vector<Vec6> counts;
  std::size_t size() const { return t.size(); }
};

/// One calibrated sample in the body frame: gyro in rad/s, specific force in g (1 g upward
/// when at rest, i.e. the accelerometer measures minus gravity).
struct ImuSample {
  double t = 0.0;
  Vec3 gyro_rad_s = Vec3::Zero();
  Vec3 accel_g = Vec3::Zero();
};
using ImuLog = std::vector<ImuSample>;

/// Per-sample bitmask of faulty channels (bit c set: channel c unusable).
using ChannelFaultMask = std::vector<std::uint8_t>;
inline bool isFaulty(std::uint8_t mask, int channel) { return (mask >> channel) & 1u; }

/// Orientation ground truth or estimate. `valid[i] == false` marks frames to skip (tracking
/// lost, marker swap) whose quaternion is meaningless.
struct RotationLog {
  std::vector<double> t;
  std::vector<Quat> q_world_body;
  std::vector<bool> valid;
  std::size_t size() const { return t.size(); }
};

/// A detected fault: `first`/`count` index the samples or frames of its source.
struct FaultInterval {
  std::string source;   ///< "imu" or "vicon"
  std::string channel;  ///< "ax".."wz" for IMU faults, "rotation" for Vicon
  std::string kind;     ///< "flat_line", "nan", "jump", "not_rotation"
  double t_start = 0.0;
  double t_end = 0.0;
  std::size_t first = 0;
  std::size_t count = 0;
};

}  // namespace ukfpano
