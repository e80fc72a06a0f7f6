#pragma once
/// IMU simulator: a known smooth trajectory turned into raw 10-bit counts in the ESE650
/// layout (through the inverse of a calibration), with noise, bias, jitter and quantisation.
/// Deterministic for a given seed.
#include <cstdint>

#include "ukfpano/filter/calibration.hpp"

namespace ukfpano::sim {

struct SimulatorOptions {
  double duration_s = 60.0;
  double rate_hz = 100.0;
  double dt_jitter = 0.15;         ///< uniform +- fraction of the nominal period
  double static_s = 1.5;           ///< initial rest, as in the real recordings
  double max_rate_rad_s = 2.5;     ///< peak angular rate per axis
  double linear_accel_g = 0.05;    ///< 1-sigma smooth linear acceleration (hand-held motion)
  double gyro_noise_counts = 0.6;  ///< matches the ESE650 gyro rest noise
  double accel_noise_counts = 0.4;
  Vec3 gyro_bias_counts{373.5, 375.5, 369.6};  ///< Wx, Wy, Wz, the ESE650 rest values
  std::uint32_t seed = 1;
  Calibration sensor = Calibration::datasheet();  ///< counts <-> units used to make raw data
};

struct SimulatedRecording {
  RawImuLog raw;
  RotationLog truth;  ///< q_world_body at each sample time
};

SimulatedRecording simulateImu(const SimulatorOptions& options = {});

}  // namespace ukfpano::sim
