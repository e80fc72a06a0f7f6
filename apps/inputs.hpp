#pragma once
/// Loading of command-line inputs shared by the subcommands.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "ukfpano/core/image.hpp"
#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/estimator.hpp"

namespace ukfpano::app {

/// Exit codes (documented in README.md).
enum ExitCode : int {
  kExitOk = 0,
  kExitUsage = 1,
  kExitInputError = 2,
  kExitNumerical = 3,  ///< numerical or runtime failure (including Vulkan errors)
  kExitNoDevice = 4,   ///< no usable Vulkan device (use --cpu)
};

/// The `--imu` formats io::loadPreparedImu reads, for the help texts.
inline constexpr const char* kImuFormatsHelp =
    "imuRawN.mat (raw counts), CSV t,gx,gy,gz,ax,ay,az, Gyroflow .gcsv, EuRoC imu0/data.csv or "
    "GoPro MP4 (GPMF telemetry)";

/// Camera frames (media::loadFrames: camN.mat, a video, an image folder with times.csv), with
/// "load: N %" progress on stderr for long reads.
FrameStack loadCameraFrames(const std::filesystem::path& path);

/// A raw ESE650 IMU file paired with its Vicon file.
TrainingSet loadTrainingSet(const std::filesystem::path& imu, const std::filesystem::path& vicon);

/// `path` if non-empty, else the embedded default.
Calibration calibrationOrDefault(const std::string& path);
FilterParams filterParamsOrDefault(const std::string& path);

/// --smooth on|off on `c` (default on: a recorded file is smoothed, docs/filter.md#smoothing).
CLI::Option* addSmoothOption(CLI::App& c, std::string& value);
inline Smoothing smoothingOption(const std::string& value) {
  return value == "off" ? Smoothing::kOff : Smoothing::kRts;
}

/// "3 faults: imu wz flat_line 12.34-14.56 s (283 samples), ..." on stderr.
void printFaultSummary(const std::string& label, const std::vector<FaultInterval>& faults,
                       double t0);

}  // namespace ukfpano::app
