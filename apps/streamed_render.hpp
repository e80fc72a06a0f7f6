#pragma once
/// The panorama as a streamed pass over the camera input: the frames flow through
/// render::stitchStreamed batch by batch (media::openFrames), so memory stays bounded by the
/// batches in flight and the panorama, not by the recording. `render` streams when only the
/// render pass needs the frames; `run` and `render` with estimates from the frames render in
/// this second pass after the digest pass (frame_digest_pass.hpp).
#include <functional>
#include <memory>
#include <string>

#include "render_setup.hpp"
#include "ukfpano/media/frame_source.hpp"
#include "ukfpano/render/stream_stitch.hpp"

namespace ukfpano::app {

/// True keeps frame `frame` (its index in the input) in the panorama (`run --parallax drop`).
using FrameFilter = std::function<bool(std::size_t frame)>;
/// Sees every batch of the first pass before the filter, on the reading thread (the seam check
/// of `run`: align::FrameAgreementStream).
using BatchTap = std::function<void(const FrameStack& batch)>;

/// The batches of `reader` (media::streamBatchFrames frames each; an empty stack at the end),
/// each shown to `tap` when given (it must outlive the batches), then filtered by `keep` when
/// set.
render::FrameBatches inputBatches(std::shared_ptr<media::FrameReader> reader, const BatchTap* tap,
                                  const FrameFilter& keep);

/// Renders `cam` through `camera` with `log` into `out` (not committed), with "render: N %"
/// progress and band lines on stderr; `first`, when given, is `cam` already opened (the first
/// pass reads it; a banded render's later passes open the input again). options.expected_frames
/// and options.progress are filled in here.
render::StreamedStitch streamPanorama(const std::string& cam, const render::CameraModel& camera,
                                      const RotationLog& log, const BackendOptions& backend,
                                      render::StreamOptions options, media::PanoramaFile& out,
                                      const render::BandOptions& bands = {},
                                      const BatchTap& tap = {}, const FrameFilter& keep = {},
                                      std::unique_ptr<media::FrameReader> first = nullptr);

/// `render`'s streamed path: streamPanorama, then what `render` prints (frames used, the
/// panorama written, stage times); throws io::InputError naming `cam` when no frame has a
/// rotation (nothing is written then).
int renderStreamed(const std::string& cam, const std::string& out_path, media::PanoramaFile& out,
                   const render::CameraModel& camera, const RotationLog& log,
                   const BackendOptions& backend, const render::StreamOptions& options,
                   const render::BandOptions& bands,
                   std::unique_ptr<media::FrameReader> first = nullptr);

/// The same where the rotations need no frames: the camera model from the input's frame size
/// (`cam` opened once for it, then read by the first pass) and the log from `source`.
int renderStreamed(const std::string& cam, const std::string& out_path, media::PanoramaFile& out,
                   const CameraOptions& camera_options, const RotationSource& source,
                   const BackendOptions& backend, const render::StreamOptions& options,
                   const render::BandOptions& bands);

}  // namespace ukfpano::app
