#pragma once
/// The IMU-to-camera rotation R_cam_imu and the camera clock offset, estimated together from
/// the gyro against the image motion (docs/alignment.md#the-imu-to-camera-rotation).
///
/// The images give each pair of frames (i, j) its relative rotation R_j_i (rays b = R_j_i a,
/// rotation-only RANSAC on feature matches), i.e. the camera-frame rotation vector
/// theta_cam = -Log(R_j_i) from i to j. The gyro, integrated over the same interval of capture
/// times (frame k stamped ts was captured at ts - offset), gives theta_imu in the IMU's axes.
/// For the right rotation, bias and offset theta_cam = R_cam_imu (theta_imu - dt b): conjugation
/// commutes with Log, so this is exact up to the bias's first-order term. Wahba's problem with
/// the bias: Gauss-Newton over (R, b) from the best of the 24 signed axis permutations, robust
/// (Huber) weights, scanned over the offsets.
#include <array>
#include <vector>

#include "ukfpano/core/image.hpp"
#include "ukfpano/core/result.hpp"
#include "ukfpano/filter/imu_types.hpp"
#include "ukfpano/render/geometry.hpp"

namespace ukfpano::align {

struct FrameDigest;  // frame_digest.hpp

/// The relative rotation of frames i < j measured from the images alone.
struct ImageRotation {
  std::size_t i = 0, j = 0;
  Mat3 R_j_i = Mat3::Identity();  ///< rays of the same world point: b_j = R_j_i a_i
  std::size_t inliers = 0;
  /// Relative weight of an error of the pair's rotation vector in each camera direction
  /// (symmetric, largest eigenvalue 1, none below 0.1), sum (I - b b^T) over the inlier rays: a
  /// narrow view fixes the roll about the optical axis less well than pan and tilt. Identity:
  /// all alike. The fit weighs its residuals r by sqrt(r^T W r).
  Mat3 weight = Mat3::Identity();
};

struct ImageRotationOptions {
  double pair_dt_s = 0.1;       ///< frames about this far apart are paired (at least adjacent)
  double max_angle_deg = 12.0;  ///< matches are searched within this of the same pixel
  /// RANSAC inlier bound: 2 px (registration's) lets near-outliers tilt the roll about the
  /// optical axis, the direction a narrow view fixes worst (0.30 deg at the 90th percentile of
  /// synthesised pairs, 0.09 deg at 1 px).
  double threshold_px = 1.0;
  int min_inliers = 20;
  double min_inlier_ratio = 0.25;
  unsigned threads = 0;
};

/// Frame k paired with frame k + step (step from pair_dt_s and the median frame interval);
/// pairs whose matches fit no rotation are left out.
std::vector<ImageRotation> measureImageRotations(const FrameStack& frames,
                                                 const render::CameraModel& camera,
                                                 const ImageRotationOptions& o = {});
/// The same from a digest that holds the default detector's features (FeatureSettings{};
/// contract), bit for bit: the FrameStack version digests the stack and calls this.
std::vector<ImageRotation> measureImageRotations(const FrameDigest& frames,
                                                 const render::CameraModel& camera,
                                                 const ImageRotationOptions& o = {});

struct ImuToCameraOptions {
  /// Offsets in [-search_s, +search_s]. Only pairs with gyro at every candidate offset take
  /// part, so a wide search loses the motion near the log's ends (karma pans in its last
  /// 0.6 s: +-1 s would leave none of it).
  double search_s = 0.5;
  double coarse_step_s = 0.010;  ///< scan step; then fine_step_s within +-2 coarse steps
  double fine_step_s = 0.001;
  double robust_deg = 0.5;  ///< Huber threshold on a pair's residual
  /// A pair's rotation error assumed at least this (the fit's own residual can be ~0 on
  /// synthetic frames, which would make every axis look perfectly known).
  double noise_floor_deg = 0.02;
  /// A camera axis whose direction is known better than this (1 sigma) counts as constrained.
  double constrained_deg = 2.0;
  /// The pairs must turn by at least this (the largest pair's angle).
  double min_rotation_deg = 1.0;
  /// A mapping "fits" when its cost is within this factor of the free rotation's; mappings
  /// within it of the best one are tied.
  double tie_ratio = 1.5;
  std::size_t min_pairs = 8;
};

struct ImuToCamera {
  Mat3 R_cam_imu = Mat3::Identity();  ///< the free least-squares rotation
  Mat3 mapping = Mat3::Identity();    ///< the best signed axis permutation
  /// The largest angle between a constrained camera axis of R_cam_imu and of `mapping` (the
  /// unconstrained ones say nothing).
  double mapping_angle_deg = 0;
  bool mapping_fits = false;  ///< mapping's cost within tie_ratio of R_cam_imu's
  /// What a caller should apply: the identity when it fits as well as the best mapping (so a
  /// recording whose motion does not decide keeps its axes), else the best mapping when it
  /// fits, else R_cam_imu.
  Mat3 chosen = Mat3::Identity();
  /// 1 - cost(best mapping) / cost(runner-up), in [0, 1]; the runner-up is the best mapping
  /// that differs from it on a constrained camera axis (mappings that differ only by a turn
  /// about an unconstrained axis are tied, not rivals).
  double confidence = 0;
  Mat3 runner_up = Mat3::Identity();
  std::vector<Mat3> tied;  ///< other mappings as good as the best (unconstrained axes)
  /// 1-sigma error of the direction of camera x, y, z (deg), from the fit's covariance.
  Vec3 axis_uncertainty_deg = Vec3::Zero();
  std::array<bool, 3> constrained{};
  Vec3 gyro_bias_rad_s = Vec3::Zero();  ///< IMU axes, on top of what the log already removed
  double offset_s = 0;                  ///< ts = t_capture + offset_s
  /// 1 - cost(best offset) / cost(best offset outside +-0.1 s), in [0, 1].
  double offset_confidence = 0;
  double residual_rms_deg = 0;  ///< per pair, after the fit
  double max_rotation_deg = 0;  ///< the largest pair rotation seen in the images
  std::size_t pairs = 0;
};

/// From measured pair rotations, the frames' stamps (contract: every pair's i and j index
/// them) and the gyro (IMU axes, strictly increasing times; bias need not be removed). Fails with
/// the reason: too few pairs, too little motion, motion that constrains no axis (a constant rate is
/// indistinguishable from bias), a best offset on the search edge.
Result<ImuToCamera> estimateImuToCamera(const std::vector<ImageRotation>& rotations,
                                        const std::vector<double>& frame_ts, const ImuLog& gyro,
                                        const ImuToCameraOptions& o = {});

/// measureImageRotations, then the estimate.
Result<ImuToCamera> estimateImuToCamera(const FrameStack& frames, const render::CameraModel& camera,
                                        const ImuLog& gyro, const ImuToCameraOptions& o = {},
                                        const ImageRotationOptions& image = {});
Result<ImuToCamera> estimateImuToCamera(const FrameDigest& frames,
                                        const render::CameraModel& camera, const ImuLog& gyro,
                                        const ImuToCameraOptions& o = {},
                                        const ImageRotationOptions& image = {});

}  // namespace ukfpano::align
