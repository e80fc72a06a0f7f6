#pragma once
/// IMU simulator: a known smooth trajectory turned into raw 10-bit counts in the ESE650
/// layout (through the inverse of a calibration), with noise, bias, jitter and quantisation.
/// Deterministic for a given seed.
#include <cstdint>
#include <vector>

#include "ukfpano/filter/calibration.hpp"

namespace ukfpano::sim {

/// Clock of the simulated recordings (Unix-like seconds, as in real files): a sample at
/// simulated time t seconds has raw.t = kStartTimeS + t; the first comes one (jittered)
/// period after t = 0.
inline constexpr double kStartTimeS = 1.0e9;

/// What the simulated body does after the static start.
enum class Motion {
  /// Smooth random rates on all three axes, up to max_rate_rad_s (it tumbles, roll through
  /// +-180 deg): exercises the filter at every attitude. The tests' and benchmarks' motion.
  kRandom,
  /// A person capturing a panorama (PanoramaCapture): the demo's motion.
  kPanoramaCapture,
};

/// A hand-held panorama capture. After the static start the camera tilts to each row's
/// elevation in turn, pauses, makes one full 360 deg yaw turn that speeds up and slows down,
/// and pauses again; the rows alternate the turning direction (a person turns back rather
/// than winding up). The turns share the time the static start, the row changes and the
/// pauses leave. Hand jitter and a slow small roll ride on top; the smooth linear
/// acceleration is SimulatorOptions::linear_accel_g.
struct PanoramaCapture {
  /// Optical-axis (body +x) elevation of each row, deg, + up, in capture order. The default
  /// pinhole frame is 46.8 deg tall: rows 38-40 deg apart overlap by 7-9 deg, and the
  /// +-58 deg rows reach +-81 deg, so the panorama covers the sphere but the polar caps.
  std::vector<double> row_elevations_deg{58.0, 20.0, -20.0, -58.0};
  double row_change_s = 1.5;     ///< tilting from one row to the next (the first: from rest)
  double pause_s = 0.5;          ///< holding the row (jitter only) before and after its turn
  double speed_variation = 0.4;  ///< turn speed swings +- this fraction, 3 times a turn; <= 1
  double roll_deg = 3.0;         ///< peak slow roll (0.05-0.8 Hz): nobody holds the horizon
  double jitter_deg = 0.6;       ///< peak hand wobble per axis (0.5-4 Hz)
};

/// One row of a panorama capture; times are simulated seconds (raw.t - kStartTimeS).
struct CaptureRow {
  double elevation_rad = 0.0;   ///< optical axis, + up
  double t_change_s = 0.0;      ///< starts tilting here from the previous row (or from rest)
  double t_turn_start_s = 0.0;  ///< starts the 360 deg yaw turn, after a pause
  double t_turn_end_s = 0.0;    ///< stops it; a pause follows
  int direction = 1;            ///< +1: yaw increases (turning left, seen from above)
};

/// A raw channel stuck at a constant count, written over the simulated counts: the ESE650
/// fault (set 4's wz sits at 382 counts, 12 from its rest value, for 2.8 s) that prepareImu
/// must detect and the filter must ride through.
struct StuckChannel {
  int channel = kWz;       ///< kAx..kWz
  double t_start_s = 0.0;  ///< raw.t - kStartTimeS
  double duration_s = 0.0;
  double count = 382.0;
};

/// A short push on the body (the photographer is jostled): world-frame linear acceleration
/// with a raised-cosine profile, on top of the smooth one. |accel| leaves 1 g, which the
/// filter must not take for tilt.
struct LinearBurst {
  double t_start_s = 0.0;  ///< raw.t - kStartTimeS
  double duration_s = 0.0;
  Vec3 peak_accel_world_g = Vec3::Zero();
};

struct SimulatorOptions {
  double duration_s = 60.0;
  double rate_hz = 100.0;
  double dt_jitter = 0.15;         ///< uniform +- fraction of the nominal period
  double static_s = 1.5;           ///< initial rest, as in the real recordings
  double max_rate_rad_s = 2.5;     ///< peak angular rate per axis (Motion::kRandom)
  double linear_accel_g = 0.05;    ///< 1-sigma smooth linear acceleration (hand-held motion)
  double gyro_noise_counts = 0.6;  ///< matches the ESE650 gyro rest noise
  double accel_noise_counts = 0.4;
  Vec3 gyro_bias_counts{373.5, 375.5, 369.6};  ///< Wx, Wy, Wz, the ESE650 rest values
  std::uint32_t seed = 1;
  Calibration sensor = Calibration::datasheet();  ///< counts <-> units used to make raw data
  Motion motion = Motion::kRandom;
  // The {} keep designated initialisers that leave these out (simulateImu({.seed = 3}))
  // clear of -Wmissing-field-initializers.
  PanoramaCapture capture{};                   ///< Motion::kPanoramaCapture only
  std::vector<StuckChannel> stuck_channels{};  ///< either motion
  std::vector<LinearBurst> linear_bursts{};    ///< either motion
};

struct SimulatedRecording {
  RawImuLog raw;
  RotationLog truth;  ///< q_world_body at each sample time
};

SimulatedRecording simulateImu(const SimulatorOptions& options = {});

/// The rows of options.capture laid out in time; a contract violation when the turns would
/// get no time (duration_s too short for the rows, row changes and pauses).
std::vector<CaptureRow> panoramaCaptureRows(const SimulatorOptions& options);

}  // namespace ukfpano::sim
