#pragma once
/// --imu-to-cam for the commands that pair an IMU with frames (run, and render, align, refine
/// with --imu): the IMU-to-camera rotation given, or estimated from the gyro against the frames
/// (docs/alignment.md#the-imu-to-camera-rotation).
#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/render/geometry.hpp"

namespace ukfpano::app {

/// CLI check for --imu-to-cam: "auto" or what parseImuToCamera reads; "" when valid, else its
/// reason (a usage error, exit 1).
std::string imuToCamValidator(const std::string& value);

/// The --imu-to-cam option on `c`, default "auto".
CLI::Option* addImuToCamOption(CLI::App& c, std::string& value);

/// Turns `imu` into the camera frame and returns the rotation applied (R_cam_imu). `option` is
/// "auto" or a rotation (validated). With "auto" and frames (their digest, with the default
/// detector's features), the rotation is estimated from them and printed on stderr, with a warning
/// where the motion leaves it weak; when the estimate fails, or with no frames (synth), the IMU's
/// axes are taken as the camera's, with a warning in the first case. `how` receives "given",
/// "estimated" or "assumed"; `gyro_offset_s`, when estimated, the clock offset found with it (the
/// fallback of autoTimeOffset).
Mat3 orientImu(PreparedImu& imu, const std::string& option, const align::FrameDigest* frames,
               const render::CameraModel* camera, std::string* how = nullptr,
               std::optional<double>* gyro_offset_s = nullptr);

/// "x,y,z" for a signed axis permutation, else the quaternion "q_cam_imu = w,x,y,z".
std::string describeImuToCam(const Mat3& R_cam_imu);

}  // namespace ukfpano::app
