#pragma once
/// Video of a growing panorama (OpenCV VideoWriter, FFmpeg backend): MP4 (mp4v) or AVI (MJPG)
/// by extension. Written to a temporary and renamed by close(), so a failed run leaves
/// nothing behind.
#include <filesystem>
#include <memory>

#include "ukfpano/core/image.hpp"

namespace ukfpano::media {

class VideoFile {
 public:
  /// Frames are resized (area averaging) to width x height when they differ.
  VideoFile(const std::filesystem::path& path, int width, int height, double fps);
  ~VideoFile();
  VideoFile(const VideoFile&) = delete;
  VideoFile& operator=(const VideoFile&) = delete;

  /// Appends one frame; uncovered (alpha 0) pixels show the black background.
  void write(const Rgba8Image& frame);
  /// Finishes the file and renames it into place.
  void close();
  int framesWritten() const { return frames_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int frames_ = 0;
};

}  // namespace ukfpano::media
