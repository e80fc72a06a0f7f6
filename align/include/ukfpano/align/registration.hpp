#pragma once
/// Image registration: the prior's per-frame rotations (the UKF, or any rotation log) refined
/// from the frames themselves, the IMU holding what the images cannot (gravity, frames without
/// image links). docs/registration.md has the method and its measured accuracy.
///
/// 1. Pairs from the prior: frames whose fields of view overlap by at least min_overlap; each
///    frame keeps its best_partners best-overlapping partners plus random_partners random
///    other overlapping ones (loop closures), so the pair count grows linearly with the frames.
/// 2. Features (ORB by default, a low FAST threshold so dark and low-texture frames still link)
///    matched by brute force with the ratio test; each pair verified by a two-point
///    rotation-only RANSAC on the camera rays (r_j = R_j_i r_i) and gated against the prior.
/// 3. One joint solve (Ceres) over the world-frame tangent corrections d_k of every frame,
///    R_world_cam_k = Exp(d_k) R0_k: ray residuals f (R_i a - R_j b) in pixels (Huber),
///    relative priors between consecutive frames from the prior (Huber at 3 sigma, none across
///    a gyro fault or a gap), and a weak absolute prior per frame that fixes the gauge and keeps
///    the prior's gravity direction.
/// 4. Output: the prior log corrected by the per-frame corrections, interpolated (slerp)
///    between frame times and held beyond the first and last frame.
/// Optionally (RegistrationOptions::calibrate) the focal length and k1 of a fisheye or radtan
/// lens are solved for with the rotations: a coarse focal from the prior's turns, then rounds
/// of linking and solving with the lens free (symmetric transfer errors in pixels).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ukfpano/align/pair_options.hpp"
#include "ukfpano/core/image.hpp"
#include "ukfpano/core/result.hpp"
#include "ukfpano/filter/imu_types.hpp"
#include "ukfpano/render/geometry.hpp"

namespace ukfpano::align {

struct FrameDigest;  // frame_digest.hpp

enum class FeatureKind { kOrb, kAkaze, kSift };
std::optional<FeatureKind> parseFeatureKind(const std::string& s);
const char* toString(FeatureKind f);

/// The lens families registration self-calibrates (docs/registration.md#lens-self-calibration):
/// OpenCV's fisheye (Kannala-Brandt, cv::fisheye) and radial-tangential (cv::calibrateCamera)
/// models with the focal length (fx = fy) and k1 free, every other coefficient zero.
enum class LensFamily { kFisheye, kRadtan };
std::optional<LensFamily> parseLensFamily(const std::string& s);  ///< "fisheye", "radtan"
const char* toString(LensFamily f);

struct RegistrationOptions {
  PairOptions pairs;
  // Features and matching.
  FeatureKind features = FeatureKind::kOrb;
  int max_features = 2000;
  /// ORB's FAST threshold: low, so that dark frames still give keypoints; frames that give
  /// fewer than max_features / 2 are detected again with the second, lower one (sky, water).
  int fast_threshold = 5;
  int low_texture_fast_threshold = 1;
  double ratio = 0.8;  ///< Lowe's ratio test
  /// Matches are searched near where the prior puts each keypoint: first within this angle,
  /// then, for pairs that do not verify, within max_prior_disagreement_deg.
  double narrow_window_deg = 3.0;
  // Verification.
  int ransac_hypotheses = 300;
  double ransac_threshold_px = 2.0;
  int min_inliers = 15;
  double min_inlier_ratio = 0.25;
  double max_prior_disagreement_deg = 15.0;
  int max_matches_per_pair = 200;  ///< inliers kept per pair for the solve (spread over frame)
  // Solve.
  double ray_huber_px = 1.0;
  /// After a solve, pairs whose residual RMS exceeds this (and 3 medians of all pairs') are
  /// dropped and the solve repeated (at most twice).
  double pair_rejection_px = 2.0;
  /// Ray residuals weighted by 1 / keypoint scale (features from coarser pyramid levels are
  /// located less precisely).
  bool weight_by_scale = true;
  /// Relative prior between consecutive frames dt apart: sigma^2 = rel_sigma_rad^2 * dt / 0.1 s
  /// (a random walk at the rate the UKF's consecutive frames disagree, ~0.35 deg per 0.1 s on
  /// ESE650 set 8, docs/registration.md).
  double relative_sigma_deg = 0.35;
  double relative_huber_sigmas = 3.0;
  double absolute_sigma_deg = 2.0;
  int max_iterations = 50;
  /// Consecutive frames further apart than this, or with a gyro fault between them, get no
  /// relative prior.
  double max_prior_gap_s = 1.5;
  // Lens self-calibration.
  /// When set, the focal length (fx = fy, pixels) and k1 of this lens family are estimated
  /// with the rotations: the camera model given then only supplies the frame size, the fixed
  /// principal point and a starting focal length (its fx), which a coarse estimate from the
  /// prior's rotations and the matches' pixel motion replaces first.
  std::optional<LensFamily> calibrate;
  /// The calibration is refused (a Failure) when the prior turns the optical axis by less than
  /// this over the frames, or when the focal length's standard deviation exceeds this fraction.
  double calibration_min_turn_deg = 3.0;
  double calibration_max_focal_sigma = 0.02;
  /// ... or when the focal length from the images and the one from the prior's turns alone
  /// (the coarse estimate) differ by more than this fraction (the prior's turns are then
  /// wrong), or when more frame pairs fit no rotation than verify one (translation).
  /// (The coarse estimate is rough when the turns between frames are small: 245 px against the
  /// images' 318 on a 5 deg pan through a 316 px fisheye.)
  double calibration_max_coarse_disagreement = 0.5;
  /// Link-and-solve rounds: the pairs are matched and verified again with the lens of the
  /// previous solve until the focal length moves by less than calibration_focal_tolerance.
  int calibration_rounds = 4;
  double calibration_focal_tolerance = 1e-3;
  /// The starting k1; with hold_lens the lens (camera fx, this k1) is held instead of
  /// estimated: registration through a known lens of the `calibrate` family (the reference
  /// the tests compare the calibrated rotations with).
  double calibration_start_k1 = 0;
  bool hold_lens = false;
  /// The lens is calibrated on the frames where the prior turns at least this fraction of its
  /// fastest (turn rates over windows of calibration_rate_window_s), the rotations then
  /// registered on every frame through it: a recording that flies forward and pans for a moment
  /// (the shared GoPro recording) constrains the focal length through the pan alone, and its
  /// flight, whose frames fit no rotation and whose prior turns by the gyro's residual bias,
  /// would pull it away (docs/registration.md#lens-self-calibration). When every frame turns
  /// that fast, all take part in one pass.
  double calibration_min_rate_of_peak = 0.25;
  double calibration_rate_window_s = 1.0;
  // Rotation log of the prior.
  double max_gap_s = 0.1;  ///< prior gaps not bridged (as in matchFrames)
  unsigned threads = 0;    ///< 0: one per core
  std::uint32_t seed = 1;  ///< RANSAC and random partners: the result is deterministic
  /// Called with a stage name ("detect", "match", "solve") and progress within it.
  std::function<void(const char* stage, std::size_t done, std::size_t total)> progress;
};

/// Why a frame kept its prior rotation (the solve moved it only through its neighbours).
enum class UnlinkedReason { kNoOverlap, kNoFeatures, kNoVerifiedPair, kRotationInconsistent };
const char* toString(UnlinkedReason r);

struct UnlinkedFrame {
  std::size_t frame = 0;  ///< index into the frame stack
  UnlinkedReason reason = UnlinkedReason::kNoOverlap;
};

/// A time span (capture clock, the prior's) whose overlapping pairs had matches that fit no
/// rotation: translation (parallax) or moving objects.
struct InconsistentSpan {
  double t_start = 0, t_end = 0;
  std::size_t first_frame = 0, frames = 0;
};

/// A self-calibrated lens: OpenCV's camera matrix [f 0 cx; 0 f cy; 0 0 1] and distortion
/// coefficients (fisheye: k1 0 0 0; radtan: k1 0 0 0 0), pixel centres at integers.
struct LensEstimate {
  LensFamily family = LensFamily::kFisheye;
  int width = 0, height = 0;
  double focal_px = 0, k1 = 0;
  double cx = 0, cy = 0;  ///< fixed, the starting model's principal point
  /// Standard deviations from the solve's covariance (the pixel residuals weighted by their
  /// own scatter, the priors by their sigmas): the keypoints' noise, not a detector's bias.
  double focal_sigma_px = 0, k1_sigma = 0;
  double focal_k1_correlation = 0;
  double coarse_focal_px = 0;  ///< from the prior's rotations and the pixel motion alone
  double turn_deg = 0;         ///< the largest angle between two frames' optical axes (prior)
  int rounds = 0;              ///< link-and-solve rounds
  /// The frames it was calibrated on (RegistrationOptions::calibration_min_rate_of_peak) and
  /// their capture-time span on the prior's clock: every frame with a prior, or those where the
  /// prior turns.
  std::size_t frames = 0;
  double t_start = 0, t_end = 0;
};

/// The estimate as a camera model (fisheye or radtan, fx = fy = f, distortion k1 and zeros):
/// what the frames are registered and rendered through, and what media::writeLensFile writes
/// for --lens.
render::CameraModel lensCameraModel(const LensEstimate& lens);

struct RegistrationReport {
  std::size_t frames = 0;  ///< frames with a prior rotation (taking part)
  std::size_t frames_outside_prior = 0;
  std::size_t frames_linked = 0;  ///< in at least one verified pair
  std::size_t pairs_tried = 0;
  std::size_t pairs_verified = 0;
  std::size_t pairs_inconsistent = 0;  ///< many matches, no rotation fits them
  std::size_t pairs_contradicting_prior = 0;
  std::size_t pairs_rejected_by_solve = 0;  ///< verified, but the joint solution disagrees
  std::size_t matches_used = 0;             ///< inlier rays in the solve
  std::size_t mean_features = 0;
  double residual_rms_px_before = 0;  ///< ray residuals of the used inliers, prior rotations
  double residual_rms_px_after = 0;
  double max_correction_deg = 0;
  double mean_correction_deg = 0;
  int solver_iterations = 0;
  bool solver_converged = false;
  std::vector<UnlinkedFrame> unlinked;
  std::vector<InconsistentSpan> inconsistent_spans;
  std::vector<std::size_t> frames_in_gyro_faults;  ///< frames whose relative prior was dropped
  std::optional<LensEstimate> lens;                ///< with RegistrationOptions::calibrate
  struct Stages {
    /// detect_s: readying the digest's features for matching; with the FrameStack entry point
    /// also the detection itself (the digest's, of every frame).
    double pairs_s = 0, detect_s = 0, match_s = 0, verify_s = 0, solve_s = 0;
    double calibrate_s = 0;  ///< the coarse focal estimate (the rounds count in the others)
  } stages;
  /// One line for a log: frames linked, pairs, residuals.
  std::string summary() const;
};

struct Registration {
  RotationLog rotations;                 ///< the prior's times, corrected
  std::vector<double> frame_times;       ///< capture times (prior clock) of the frames used
  std::vector<std::size_t> frame_index;  ///< their indices in the frame stack
  std::vector<Quat> q_world_cam;         ///< refined rotation of each frame used
  RegistrationReport report;
};

/// The refined rotation log, or why there is none (no frame within the prior, a camera model
/// for another frame size, the solve failing; with options.calibrate: motion that does not
/// constrain the focal length: too little turn of the optical axis, mostly translation, a
/// prior whose turns disagree with the images, or a focal length whose standard deviation
/// exceeds calibration_max_focal_sigma). `gyro_faults` (the IMU's fault
/// intervals on the prior's clock, may be empty) drop the relative priors across them. Frames
/// stamped ts were captured at ts - time_offset_s on the prior's clock. Deterministic for a given
/// input.
Result<Registration> refineRotations(const FrameStack& frames, const render::CameraModel& camera,
                                     const RotationLog& prior, double time_offset_s,
                                     const std::vector<FaultInterval>& gyro_faults = {},
                                     const RegistrationOptions& options = {});
/// The same from a digest that holds the features of featureSettings(options) (contract), bit
/// for bit: the FrameStack version digests the stack and calls this. frame_index then indexes
/// the digest's frames.
Result<Registration> refineRotations(const FrameDigest& frames, const render::CameraModel& camera,
                                     const RotationLog& prior, double time_offset_s,
                                     const std::vector<FaultInterval>& gyro_faults = {},
                                     const RegistrationOptions& options = {});

/// The frames outside the report's rotation-inconsistent spans (`run --parallax drop`).
FrameStack withoutInconsistentSpans(const FrameStack& frames, const RegistrationReport& report);

/// True when frame `frame` (an index of the registered frames) lies in one of the report's
/// rotation-inconsistent spans: the frame filter of a streamed render with `--parallax drop`.
bool inInconsistentSpan(const RegistrationReport& report, std::size_t frame);

}  // namespace ukfpano::align
