#pragma once
/// Camera clock offset from the images and the rotations alone. For a candidate offset d the
/// frame stamped ts gets the rotation at ts - d; each overlapping pair of frames is then
/// warped into each other by its relative rotation and compared by normalised cross
/// correlation. The offset is the minimum of the mean (1 - NCC) over the pairs, searched
/// coarse to fine (20 ms on 80 x 60 images, then 2 ms on 160 x 120, then a parabola).
///
/// Only frames that have a rotation at every candidate offset take part (frames within the
/// search range of the log's ends or of a tracking gap are left out), so the cost cannot
/// prefer offsets that merely keep more frames inside the log.
///
/// Why pairs far apart in time: a time shift changes the relative rotation of two frames only
/// through the difference of the angular velocities at their two times, so pairs at least a
/// quarter second apart carry the signal; time-adjacent frames hardly do.
#include "ukfpano/core/image.hpp"
#include "ukfpano/core/result.hpp"
#include "ukfpano/filter/imu_types.hpp"
#include "ukfpano/render/geometry.hpp"

namespace ukfpano::align {

struct FrameDigest;  // frame_digest.hpp

struct TimeOffsetOptions {
  double search_s = 1.0;  ///< offsets in [centre_s - search_s, centre_s + search_s]
  /// The middle of the search, rounded to the coarse step (20 ms), so the candidate offsets are
  /// those of a search about 0 that covers them: an offset known roughly beforehand (the
  /// gyro-against-images offset of align::estimateImuToCamera) bounds the search to its
  /// neighbourhood.
  double centre_s = 0.0;
  /// The centre is an estimate of the offset (not merely the middle of the range): refused
  /// after 5 coarse evaluations when it fits no better than offsets 0.12 and 0.24 s from it,
  /// as a flat cost does (docs/alignment.md).
  bool centre_is_estimate = false;
  double max_gap_s = 0.1;       ///< rotation-log gaps not bridged (as in matchFrames)
  double min_pair_dt_s = 0.25;  ///< pairs closer in time carry little signal
  double max_pair_angle_deg = 35.0;
  std::size_t max_pairs = 400;
  unsigned threads = 0;
};

struct TimeOffset {
  double offset_s = 0;       ///< ts = t_capture + offset_s
  double uncertainty_s = 0;  ///< standard error over 8 disjoint groups of pairs
  double confidence = 0;     ///< 1 - cost(best) / cost(best outside +-0.1 s), in [0, 1]
  std::size_t pairs = 0;
  std::size_t evaluations = 0;  ///< cost evaluations (candidate offsets)
};

/// The offset, or why the frames and rotations do not determine it (too few overlapping pairs,
/// motion that does not constrain it, a minimum at the edge of the search range, too uncertain).
/// The first two gates are checked after the coarse pass, so a refusal costs no fine pass.
Result<TimeOffset> estimateTimeOffset(const FrameStack& frames, const render::CameraModel& camera,
                                      const RotationLog& rotations,
                                      const TimeOffsetOptions& o = {});

/// The same from a digest with its grey levels (DigestOptions::time_offset_levels; contract),
/// bit for bit: the FrameStack version digests the stack and calls this.
Result<TimeOffset> estimateTimeOffset(const FrameDigest& frames, const render::CameraModel& camera,
                                      const RotationLog& rotations,
                                      const TimeOffsetOptions& o = {});

}  // namespace ukfpano::align
