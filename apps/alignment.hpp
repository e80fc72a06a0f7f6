#pragma once
/// Camera-IMU time alignment for the commands (align, render --time-offset auto, run).
#include <optional>
#include <stdexcept>
#include <string>

#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/align/time_offset.hpp"

namespace ukfpano::app {

/// The estimate refused to guess: the CLI exits with kExitNumerical and the reason.
class AlignmentRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The offset from the frames' digest (with its grey levels), printed with its uncertainty on
/// stderr; throws AlignmentRefused.
/// When `gyro_offset_s` (the gyro-against-images offset of the IMU-to-camera estimate) is
/// given, the frame-based search covers 0.3 s either side of it (at most search_s), and when
/// that estimate refuses, the gyro offset is used instead, with a line saying so.
double autoTimeOffset(const align::FrameDigest& frames, const render::CameraModel& camera,
                      const RotationLog& log, double search_s = 1.0,
                      std::optional<double> gyro_offset_s = std::nullopt);

/// CLI check for --time-offset: seconds in [-3600, 3600] or "auto"; "" when valid.
std::string timeOffsetValidator(const std::string& value);

}  // namespace ukfpano::app
