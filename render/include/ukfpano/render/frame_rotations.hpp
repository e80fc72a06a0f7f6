#pragma once
/// Rotation of each camera frame, from an orientation log on the IMU/Vicon clock.
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano::render {

struct MatchedFrames {
  std::vector<std::uint32_t> frame_index;  ///< frames that got a rotation, in time order
  std::vector<glm::mat3> R_world_cam;
  std::size_t outside_range = 0;  ///< frames before the first or after the last rotation
  std::size_t in_gap = 0;         ///< frames inside a tracking gap longer than max_gap_s
  std::size_t skipped() const { return outside_range + in_gap; }
};

/// The frame stamped ts was captured at ts - offset_s on the rotation clock (the camera file
/// convention `ts = t_capture + offset`); its rotation is the slerp of the log there. The
/// camera frame is the body frame (R_world_cam = R_world_body).
MatchedFrames matchFrames(const std::vector<double>& ts, const RotationLog& log, double offset_s,
                          double max_gap_s = 0.1);

/// Float rotation matrix of a unit quaternion.
glm::mat3 toMat3(const Quat& q);

}  // namespace ukfpano::render
