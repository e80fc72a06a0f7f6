#include "ukfpano/render/stream_stitch.hpp"

#include <algorithm>
#include <exception>
#include <optional>
#include <thread>
#include <utility>

#include "ukfpano/core/bounded_queue.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/render/prefilter.hpp"

namespace ukfpano::render {
namespace {

/// A batch between stages, or the error that ended the stage before.
struct Batch {
  FrameStack frames;
  MatchedFrames matched;
  std::exception_ptr error;
};

/// The counts of the first pass (the same in every pass).
struct PassCounts {
  std::size_t read = 0, used = 0, outside_range = 0, in_gap = 0;
  double first_ts = 0, last_ts = 0;
};

/// One pass over the input into one region: a reader thread, a prefilter thread and the
/// compositor on the calling thread. A failing stage sends its error down the pipeline; a
/// failing compositor closes the queues, which stops the stages above it.
Rgba8Image streamRegion(Renderer& renderer, const OpenFrameBatches& open, const CompositeJob& shape,
                        const Region& region, const RotationLog& rotations,
                        const StreamOptions& options, PassCounts& counts, StreamTimes& times,
                        RenderStats& stats) {
  BoundedQueue<Batch> read_q(options.queue_batches), ready_q(options.queue_batches);
  double read_s = 0, prefilter_s = 0;
  std::jthread reader([&] {
    try {
      FrameBatches next = open();
      for (;;) {
        const Stopwatch t;
        Batch b{.frames = next(), .matched = {}, .error = {}};
        read_s += t.seconds();
        if (b.frames.count() == 0) break;
        if (!read_q.push(std::move(b))) return;
      }
    } catch (...) {
      read_q.push({.frames = {}, .matched = {}, .error = std::current_exception()});
    }
    read_q.close();
  });
  std::jthread prefilter([&] {
    const StitchOptions& so = options.stitch;
    while (std::optional<Batch> b = read_q.pop()) {
      if (!b->error) {
        try {
          const Stopwatch t;
          b->matched = matchFrames(b->frames.ts, rotations, so.time_offset_s, so.max_gap_s);
          // One thread: the pipeline's stages are the parallelism (the result is the same).
          if (!b->matched.frame_index.empty()) sharpenFrames(b->frames, options.sharpen, 1);
          prefilter_s += t.seconds();
        } catch (...) {  // out of memory: sent on like the reader's errors
          b->error = std::current_exception();
        }
      }
      if (!ready_q.push(std::move(*b))) break;
    }
    ready_q.close();
    read_q.close();
  });

  std::unique_ptr<FrameAccumulator> acc;
  Rgba8Image out;
  try {
    acc = renderer.accumulate(shape, region, options.expected_frames, &stats);
    PassCounts c;
    while (std::optional<Batch> b = ready_q.pop()) {
      if (b->error) std::rethrow_exception(b->error);
      UKFPANO_ENSURE(b->frames.width == shape.camera.width &&
                     b->frames.height == shape.camera.height);
      UKFPANO_ENSURE(c.read == 0 || b->frames.ts.front() > c.last_ts);
      if (c.read == 0) c.first_ts = b->frames.ts.front();
      c.last_ts = b->frames.ts.back();
      c.read += b->frames.count();
      c.used += b->matched.frame_index.size();
      c.outside_range += b->matched.outside_range;
      c.in_gap += b->matched.in_gap;
      const Stopwatch t;
      CompositeJob job = shape;
      job.frames = &b->frames;
      job.frame_index = std::move(b->matched.frame_index);
      job.R_world_cam = std::move(b->matched.R_world_cam);
      if (options.stitch.photometric)
        setPhotometric(job, *options.stitch.photometric, c.read - b->frames.count());
      acc->add(job);
      times.composite_s += t.seconds();
      if (options.progress) options.progress(c.read, options.expected_frames);
    }
    const Stopwatch t;
    out = acc->finish();
    times.composite_s += t.seconds();
    counts = c;
  } catch (...) {
    ready_q.close();
    read_q.close();
    throw;  // the jthreads join on the way out
  }
  reader.join();
  prefilter.join();
  times.read_s += read_s;
  times.prefilter_s += prefilter_s;
  return out;
}

/// The sink on a thread of its own: band k is encoded while band k + 1 renders.
class SinkThread {
 public:
  SinkThread(RowSink& sink, StreamTimes& times)
      : queue_(1), thread_([this, &sink, &times] {
          while (std::optional<Rgba8Image> rows = queue_.pop()) {
            if (error_) continue;  // drain
            try {
              const Stopwatch t;
              sink.write(*rows);
              times.write_s += t.seconds();
            } catch (...) {
              error_ = std::current_exception();
            }
          }
        }) {}
  ~SinkThread() { queue_.close(); }

  void write(Rgba8Image rows) { queue_.push(std::move(rows)); }
  /// Waits for every band to be written; rethrows the sink's error.
  void finish() {
    queue_.close();
    thread_.join();
    if (error_) std::rethrow_exception(error_);
  }

 private:
  BoundedQueue<Rgba8Image> queue_;
  std::exception_ptr error_;
  std::jthread thread_;
};

}  // namespace

StreamedStitch stitchStreamed(Renderer& renderer, const OpenFrameBatches& open,
                              const CameraModel& camera, const RotationLog& rotations,
                              const StreamOptions& options, RowSink& sink, const BandOptions& bands,
                              const BandProgress& progress) {
  const Stopwatch wall;
  StreamedStitch r;
  CompositeJob shape;
  shape.pano = options.stitch.pano;
  shape.camera = camera;
  shape.blend = options.stitch.blend;
  if (options.stitch.photometric) {
    shape.compensate = true;
    shape.vignetting = options.stitch.photometric->vignetting;
  }
  const int W = shape.pano.width, H = shape.pano.height;
  const bool whole = !bands.force && fitsOneGo(shape.pano);
  UKFPANO_ENSURE(whole || (bands.rows > 0 && bands.region_width > 0));
  const int rows = whole ? H : std::min(bands.rows, kMaxPanoramaSide / 2);
  const int region_w = whole ? W : std::min(bands.region_width, kMaxPanoramaSide);
  const int band_count = (H + rows - 1) / rows;
  std::size_t covered = 0;
  SinkThread writer(sink, r.times);
  for (int b = 0; b < band_count; ++b) {
    const int y0 = b * rows, h = std::min(rows, H - y0);
    if (progress && !whole) progress(b, band_count, y0, h);
    Rgba8Image band(W, h);
    for (int x0 = 0; x0 < W; x0 += region_w) {
      const Region region{x0, y0, std::min(region_w, W - x0), h};
      PassCounts counts;
      Rgba8Image part =
          streamRegion(renderer, open, shape, region, rotations, options, counts, r.times, r.stats);
      if (b == 0 && x0 == 0) {
        r.frames_read = counts.read;
        r.used = counts.used;
        r.outside_range = counts.outside_range;
        r.in_gap = counts.in_gap;
        r.first_ts = counts.first_ts;
        r.last_ts = counts.last_ts;
        if (r.used == 0) {
          writer.finish();
          r.times.wall_s = wall.seconds();
          return r;  // nothing written
        }
      }
      if (whole) {
        band = std::move(part);
      } else {
        for (int y = 0; y < h; ++y)
          std::copy_n(part.at(0, y), std::size_t(region.width) * 4, band.at(x0, y));
      }
    }
    covered += band.coveredPixels();
    writer.write(std::move(band));
  }
  writer.finish();
  r.covered = double(covered) / (double(W) * H);
  r.times.wall_s = wall.seconds();
  return r;
}

}  // namespace ukfpano::render
