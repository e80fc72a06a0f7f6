#pragma once
/// `render --video` and `run --video`: stitches frame by frame with render::Panorama (the
/// streaming renderer) and writes the growing panorama as a video, then the final panorama as
/// an image. The frames come from a gathered job or straight from the input, batch by batch.
#include <filesystem>
#include <string>

#include "streamed_render.hpp"
#include "ukfpano/render/renderer.hpp"
#include "ukfpano/render/stitch.hpp"

namespace ukfpano::app {

struct VideoOptions {
  std::string path;
  double fps = 30.0;
  int every = 1;         ///< one video frame per this many camera frames
  int max_width = 2048;  ///< video frames are scaled down to at most this width
};

struct StreamResult {
  double covered = 0;       ///< fraction of the final panorama
  double add_frames_s = 0;  ///< time in Panorama::addFrame
  int video_frames = 0;
  std::size_t frames_read = 0;                          ///< streamed input: frames read
  std::size_t used = 0, outside_range = 0, in_gap = 0;  ///< as render::MatchedFrames counts
};

/// The job's frames in order. Needs a Vulkan renderer (its device streams the frames) and a
/// panorama of at most 16384 x 8192 (InputError otherwise).
StreamResult renderVideo(const render::Renderer& renderer, const render::CompositeJob& job,
                         const std::filesystem::path& out, const VideoOptions& video);

/// The same from the input's batches (inputBatches), one batch of frames in memory at a time:
/// each batch's frames get their rotations (render::planStitch with `options`), the prefilter
/// (`sharpen`) and go in, oldest first; `declared` frames for the progress line. Nothing is
/// written when no frame has a rotation (used == 0).
StreamResult renderVideo(const render::Renderer& renderer, const render::FrameBatches& next,
                         std::size_t declared, const render::CameraModel& camera,
                         const RotationLog& log, const render::StitchOptions& options,
                         float sharpen, const std::filesystem::path& out,
                         const VideoOptions& video);

}  // namespace ukfpano::app
