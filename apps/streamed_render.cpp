#include "streamed_render.hpp"

#include <cstdio>
#include <memory>
#include <utility>

#include "inputs.hpp"
#include "ukfpano/io/errors.hpp"

namespace ukfpano::app {
namespace {

/// GPU frame memory per dispatch when streaming: 873 frames of 320 x 240. Every dispatch but
/// the last makes a pass over the touched part of the float accumulator (128 MiB at 4096 x
/// 2048): 1113 frames rendered in process took 2.44, 2.52, 3.08-3.63 and 3.39-3.98 s with 512,
/// 256, 128 and 64 MiB (1 to 6 dispatches, idle machine, 2 cores, llvmpipe); the whole
/// `render` went from 5.3 s to 4.3 s between 128 and 256 MiB, peak RSS 584 -> 710 MB, which
/// does not grow with the recording.
constexpr std::uint64_t kStreamedFrameBudget = 256ull << 20;

/// The frames of `batch` that `keep` keeps; `first` is the input index of its first frame.
FrameStack filtered(FrameStack batch, std::size_t first, const FrameFilter& keep) {
  std::size_t kept = 0;
  for (std::size_t k = 0; k < batch.count(); ++k) {
    if (!keep(first + k)) continue;
    if (kept != k) {
      std::copy(batch.frame(k), batch.frame(k) + batch.frameBytes(), batch.frame(kept));
      batch.ts[kept] = batch.ts[k];
    }
    ++kept;
  }
  batch.ts.resize(kept);
  batch.rgba.resize(kept * batch.frameBytes());
  return batch;
}

}  // namespace

render::FrameBatches inputBatches(std::shared_ptr<media::FrameReader> reader, const BatchTap* tap,
                                  const FrameFilter& keep) {
  const std::size_t batch_frames = media::streamBatchFrames(reader->width(), reader->height());
  if (!tap && !keep) return [reader, batch_frames] { return reader->next(batch_frames); };
  return [reader, batch_frames, tap, keep, index = std::size_t(0)]() mutable {
    FrameStack batch = reader->next(batch_frames);
    if (tap) (*tap)(batch);
    const std::size_t at = index;
    index += batch.count();
    return keep ? filtered(std::move(batch), at, keep) : batch;
  };
}

render::StreamedStitch streamPanorama(const std::string& cam, const render::CameraModel& camera,
                                      const RotationLog& log, const BackendOptions& backend,
                                      render::StreamOptions options, media::PanoramaFile& out,
                                      const render::BandOptions& bands, const BatchTap& tap,
                                      const FrameFilter& keep,
                                      std::unique_ptr<media::FrameReader> first) {
  std::shared_ptr<media::FrameReader> opened = std::move(first);
  if (!opened) opened = media::openFrames(cam);
  if (keep && options.stitch.photometric) {
    // The compensation indexes the frames as the renderer sees them: those `keep` keeps.
    render::PhotometricModel& m = *options.stitch.photometric;
    std::vector<glm::vec3> kept;
    for (std::size_t k = 0; k < m.gains.size(); ++k)
      if (keep(k)) kept.push_back(m.gains[k]);
    m.gains = std::move(kept);
  }
  options.expected_frames = opened->declaredCount();
  ProgressLine progress;
  options.progress = [&](std::size_t read, std::size_t expected) { progress(read, expected); };
  bool first_pass = true;
  const render::OpenFrameBatches open = [&]() -> render::FrameBatches {
    std::shared_ptr<media::FrameReader> reader =
        opened ? std::exchange(opened, nullptr) : media::openFrames(cam);
    // Only the first pass feeds the tap (a banded render reads the input once per band).
    const BatchTap* pass_tap = first_pass && tap ? &tap : nullptr;
    first_pass = false;
    return inputBatches(std::move(reader), pass_tap, keep);
  };
  BackendOptions bounded = backend;
  bounded.frame_budget_bytes = kStreamedFrameBudget;
  const std::unique_ptr<render::Renderer> renderer = openRenderer(bounded);
  progress.restart();
  return render::stitchStreamed(*renderer, open, camera, log, options, out, bands,
                                [&](int band, int count, int y0, int height) {
                                  progress.restart();
                                  std::fprintf(stderr, "render: band %d/%d (rows %d-%d of %d)\n",
                                               band + 1, count, y0, y0 + height - 1,
                                               options.stitch.pano.height);
                                });
}

int renderStreamed(const std::string& cam, const std::string& out_path, media::PanoramaFile& out,
                   const render::CameraModel& camera, const RotationLog& log,
                   const BackendOptions& backend, const render::StreamOptions& options,
                   const render::BandOptions& bands, std::unique_ptr<media::FrameReader> first) {
  const render::StreamedStitch r =
      streamPanorama(cam, camera, log, backend, options, out, bands, {}, {}, std::move(first));
  std::fprintf(stderr, "frames: %zu in %s, %zu with a rotation", r.frames_read, cam.c_str(),
               r.used);
  if (r.outside_range + r.in_gap > 0)
    std::fprintf(stderr,
                 "; skipped %zu outside the rotation time range [%.3f, %.3f] s and %zu "
                 "in tracking gaps (time offset %+.3f s)",
                 r.outside_range, log.t.front(), log.t.back(), r.in_gap,
                 options.stitch.time_offset_s);
  std::fprintf(stderr, "\n");
  if (r.used == 0)
    throw io::InputError(cam, "no frame has a rotation: frame times [" +
                                  std::to_string(r.first_ts) + ", " + std::to_string(r.last_ts) +
                                  "] s minus the time offset miss the rotation log");
  out.commit();
  const render::PanoramaSpec& pano = options.stitch.pano;
  const render::StreamTimes& t = r.times;
  std::printf(
      "wrote %s: %d x %d %s, %s blend, %zu frames, %.1f %% covered; streamed in %.2f s (busy: "
      "read %.2f s, prefilter %.2f s, composite %.2f s, write %.2f s; %.0f M pixel-frame "
      "samples/s rendering)\n",
      out_path.c_str(), pano.width, pano.height, render::toString(pano.projection),
      render::toString(options.stitch.blend), r.used, 100.0 * r.covered, t.wall_s, t.read_s,
      t.prefilter_s, t.composite_s, t.write_s, double(r.stats.samples) / r.stats.total_s() / 1e6);
  return kExitOk;
}

int renderStreamed(const std::string& cam, const std::string& out_path, media::PanoramaFile& out,
                   const CameraOptions& camera_options, const RotationSource& source,
                   const BackendOptions& backend, const render::StreamOptions& options,
                   const render::BandOptions& bands) {
  std::unique_ptr<media::FrameReader> first = media::openFrames(cam);
  const render::CameraModel camera = camera_options.model(first->width(), first->height(), cam);
  const RotationLog log = source.load(nullptr, nullptr, &camera, nullptr);
  return renderStreamed(cam, out_path, out, camera, log, backend, options, bands, std::move(first));
}

}  // namespace ukfpano::app
