#pragma once
/// The whole job as a pipeline, for recordings of any length: frames flow in batches through
/// threads (read -> match and prefilter -> composite), each batch dropped once composited, so
/// memory is bounded by the batches in flight, the renderer's batch buffer and the output,
/// never by the recording. The result is bit for bit that of planStitch + sharpenFrames +
/// stitchInto on the gathered frames (tested). Panoramas that take several regions (bands)
/// read the input once per region.
#include <cstddef>
#include <functional>

#include "ukfpano/render/stitch.hpp"

namespace ukfpano::render {

/// One pass over the input: the next batch of frames (times strictly increasing across
/// batches), an empty stack after the last. May throw (the error ends the render).
using FrameBatches = std::function<FrameStack()>;
/// Starts a pass over the input.
using OpenFrameBatches = std::function<FrameBatches()>;

struct StreamOptions {
  StitchOptions stitch = {};
  float sharpen = 0.0f;             ///< prefilter amount per frame (sharpenFrames), 0: off
  std::size_t expected_frames = 0;  ///< frames the input declares (buffer sizes), 0: unknown
  std::size_t queue_batches = 1;    ///< batches waiting between two stages
  /// Called on the calling thread after each batch is composited: frames read so far in this
  /// pass, expected_frames.
  std::function<void(std::size_t read, std::size_t expected)> progress = {};
};

/// Seconds each stage was busy, summed over the passes (they overlap: their sum exceeds the
/// wall time when the pipeline works).
struct StreamTimes {
  double read_s = 0;       ///< the input's batches (decode, inflate)
  double prefilter_s = 0;  ///< matching rotations and sharpenFrames
  double composite_s = 0;  ///< FrameAccumulator::add and finish
  double write_s = 0;      ///< the sink (encoding), on its own thread
  double wall_s = 0;       ///< the whole call
};

struct StreamedStitch {
  std::size_t frames_read = 0;  ///< in the first pass
  std::size_t used = 0, outside_range = 0, in_gap = 0;
  double first_ts = 0, last_ts = 0;  ///< the first and last frame time read
  double covered = 0;                ///< fraction of the panorama's pixels
  StreamTimes times;
  RenderStats stats;
};

/// Streams the input into `sink` (whole, or band by band as stitchInto does). When no frame
/// has a rotation nothing is written (used == 0) and the caller reports it; an exception from
/// the input or the renderer leaves the sink as it was after the last band written.
StreamedStitch stitchStreamed(Renderer& renderer, const OpenFrameBatches& open,
                              const CameraModel& camera, const RotationLog& rotations,
                              const StreamOptions& options, RowSink& sink,
                              const BandOptions& bands = {}, const BandProgress& progress = {});

}  // namespace ukfpano::render
