#pragma once
/// Accuracy against ground truth: the estimate is slerped onto each valid Vicon time, its
/// heading (unobservable from gravity) aligned once to Vicon, and errors accumulated.
#include <optional>
#include <span>

#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano {

struct EvaluationOptions {
  double vicon_lag_s = 0.0;  ///< t_vicon = t_imu + lag
  /// Heading is unobservable from gravity, so the estimate's world frame is turned about z by
  /// the circular mean of the heading difference to Vicon over all compared frames (the yaw-
  /// only alignment of Zhang & Scaramuzza 2018, "A Tutorial on Quantitative Trajectory
  /// Evaluation for Visual(-Inertial) Odometry", sec. IV), or, with heading_window_s > 0, over
  /// the first heading_window_s seconds only (stricter: drift after them counts in full).
  double heading_window_s = 0.0;
  double max_gap_s = 0.05;
  /// Roll and yaw are undefined at pitch +-90 deg (gimbal lock) and ill-conditioned near it:
  /// Vicon frames with |pitch| above this are left out of roll and yaw RMS (not of the
  /// geodesic error, which has no singularity).
  double gimbal_pitch_limit_deg = 75.0;
};

struct Metrics {
  double geodesic_mean_deg = 0.0;
  double geodesic_rms_deg = 0.0;
  double geodesic_max_deg = 0.0;
  double roll_rms_deg = 0.0;
  double pitch_rms_deg = 0.0;
  double yaw_rms_deg = 0.0;
  /// The geodesic error split by swing-twist about world z (after the heading alignment):
  /// tilt, the angle between the estimated and the true up direction (what gravity observes),
  /// and heading, the twist about world up (what it cannot). Every evaluated frame counts.
  double tilt_mean_deg = 0.0;
  double tilt_rms_deg = 0.0;
  double heading_mean_deg = 0.0;
  double heading_rms_deg = 0.0;
  double heading_offset_deg = 0.0;
  std::size_t frames_evaluated = 0;
  std::size_t frames_skipped = 0;  ///< invalid Vicon frames or outside the estimate
  std::size_t gimbal_frames = 0;   ///< evaluated frames left out of roll and yaw RMS
};

/// Rotates the estimate's world frame about z by `yaw` (rad): q' = Rz(yaw) q.
Quat rotateHeading(const Quat& q_world_body, double yaw);

/// nullopt when no Vicon frame overlaps the estimate.
std::optional<Metrics> evaluate(const RotationLog& estimate, const RotationLog& vicon,
                                const EvaluationOptions& options = {});

/// Errors of rotations whose world frame is free (image registration, stitchers: no gravity
/// or heading of their own) against the truth at the same times, after the one global
/// rotation G that fits best (estimate ~ G truth; the chordal L2 mean, Hartley et al. 2013,
/// "Rotation Averaging", sec. 5.3). What remains is what ghosts in a panorama.
struct GaugeFreeErrors {
  Quat q_estimate_truth = Quat::Identity();  ///< G
  std::vector<double> error_deg;             ///< per pair, after G
  double mean_deg = 0.0;
  double max_deg = 0.0;
};
/// Contract: equal, non-zero sizes.
GaugeFreeErrors gaugeFreeErrors(std::span<const Quat> estimate, std::span<const Quat> truth);

}  // namespace ukfpano
