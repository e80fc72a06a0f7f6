#pragma once
/// `render` when only the render pass needs the frames: the input streams through
/// render::stitchStreamed batch by batch (media::openFrames), so memory stays bounded by the
/// batches in flight and the panorama, not by the recording.
#include <string>

#include "render_setup.hpp"
#include "ukfpano/render/stream_stitch.hpp"

namespace ukfpano::app {

/// Prints what `render` prints (frames used, the panorama written, stage times); throws
/// io::InputError naming `cam` when no frame has a rotation (nothing is written then).
/// options.expected_frames and options.progress are filled in here.
int renderStreamed(const std::string& cam, const std::string& out_path, media::PanoramaFile& out,
                   const CameraOptions& camera_options, const RotationSource& source,
                   const BackendOptions& backend, render::StreamOptions options,
                   const render::BandOptions& bands);

}  // namespace ukfpano::app
