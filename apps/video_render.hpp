#pragma once
/// `render --video`: stitches frame by frame with render::Panorama (the streaming renderer)
/// and writes the growing panorama as a video, then the final panorama as an image.
#include <filesystem>
#include <string>

#include "ukfpano/render/renderer.hpp"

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
};

/// Needs a Vulkan renderer (its device streams the frames) and a panorama of at most 16384 x 8192
/// (InputError otherwise).
StreamResult renderVideo(const render::Renderer& renderer, const render::CompositeJob& job,
                         const std::filesystem::path& out, const VideoOptions& video);

}  // namespace ukfpano::app
