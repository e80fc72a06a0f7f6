#pragma once
/// Photometric agreement of frames warped into each other with given rotations and lens: the
/// seam check that needs no ground truth. Frame k + gap is warped into frame k (pure rotation:
/// each ray of frame k turned into frame k + gap by R_world_cam_{k+gap}^T R_world_cam_k and
/// sampled bilinearly there) and compared in luminance where both frames see the same ray.
/// Rotations that agree with the images give a high figure; parallax, moving water and exposure
/// changes lower it for every rotation alike, so compare figures of the same frames only.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "ukfpano/core/image.hpp"
#include "ukfpano/render/frame_rotations.hpp"
#include "ukfpano/render/geometry.hpp"

namespace ukfpano::align {

struct FrameAgreementOptions {
  std::size_t gap = 10;      ///< compare frame k with frame k + gap (indices in the stack)
  int stride_px = 2;         ///< sample every stride_px-th pixel of frame k in x and y
  double min_overlap = 0.1;  ///< pairs sharing less than this fraction of samples are left out
  unsigned threads = 0;      ///< 0: one per core
};

struct FrameAgreement {
  double psnr_db = 0;        ///< luminance PSNR of all compared samples pooled
  double mean_abs_diff = 0;  ///< mean |Y_k - Y_{k+gap}| in grey levels (0..255)
  std::size_t pairs = 0;     ///< frame pairs compared
  double mean_overlap = 0;   ///< their mean shared fraction of frame k's samples
};

/// Over every pair of matched frames (k, k + gap); nullopt when no pair overlaps enough.
/// `matched` comes from render::matchFrames on the same frames (R_world_cam per frame).
std::optional<FrameAgreement> frameAgreement(const FrameStack& frames,
                                             const render::CameraModel& camera,
                                             const render::MatchedFrames& matched,
                                             const FrameAgreementOptions& options = {});

/// frameAgreement over a stream of batches (a second pass over the input, media::FrameReader),
/// for several sets of matched rotations at once (the seam check's prior and refined ones):
/// frames k and k + gap meet in a sliding window of the last `gap` frames' luma (2 bytes a
/// pixel), so the figures are frameAgreement's on the gathered frames, bit for bit, without
/// holding the recording.
class FrameAgreementStream {
 public:
  /// `matched[s]` from render::matchFrames on the frames' times (indices of the stream).
  FrameAgreementStream(const render::CameraModel& camera,
                       std::vector<render::MatchedFrames> matched,
                       const FrameAgreementOptions& options = {});
  /// The next frames of the stream (the camera's size).
  void add(const FrameStack& batch);
  std::size_t framesSeen() const { return seen_; }
  /// frameAgreement's result for matched[s] over the frames added so far.
  std::optional<FrameAgreement> result(std::size_t s) const;

  struct PairSums {
    double squared = 0, absolute = 0;
    std::size_t samples = 0, grid = 0;
  };
  struct Sample {
    int x = 0, y = 0;
    glm::vec3 ray = {};
  };

 private:
  render::CameraModel camera_;
  std::vector<render::MatchedFrames> matched_;
  FrameAgreementOptions options_;
  std::vector<std::vector<std::ptrdiff_t>> entry_;  ///< [s][stream index]: entry in matched[s]
  std::vector<Sample> grid_;
  /// The last `gap` frames' luma sums 77 R + 150 G + 29 B (their stream indices follow on to
  /// seen_).
  std::deque<std::vector<std::uint16_t>> window_;
  std::size_t seen_ = 0;
  std::vector<std::vector<PairSums>> sums_;  ///< [s]: per pair, in stream order
};

}  // namespace ukfpano::align
