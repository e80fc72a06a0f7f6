#pragma once
/// Camera frames from any accepted input (docs/conventions.md, "Camera inputs"): an ESE650
/// camera file (.mat), a video file (OpenCV videoio; each frame's time is its presentation
/// time in the container, never index / fps), or a folder of images with a `times.csv`.
/// Frames are read in batches: a reader holds one batch, whatever the recording's length.
#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>

#include "ukfpano/core/image.hpp"

namespace ukfpano::media {

class FrameReader {
 public:
  virtual ~FrameReader() = default;
  virtual int width() const = 0;
  virtual int height() const = 0;
  /// Frames the input declares (for progress). Camera files, image folders and videos with a
  /// frame index (MP4, MOV, AVI) deliver exactly this many or throw; other containers
  /// estimate it from the duration.
  virtual std::size_t declaredCount() const = 0;
  /// The next at most `max_frames` frames (RGBA, times in seconds, strictly increasing across
  /// batches); an empty stack at the end. Throws io::InputError for undecodable frames, frames
  /// without timestamps, times that do not increase, or fewer frames than declared.
  virtual FrameStack next(std::size_t max_frames) = 0;
};

/// A folder -> images + times.csv; `.mat` -> camera file; anything else -> a video file.
/// Throws io::InputError (naming the path) when it cannot be opened.
std::unique_ptr<FrameReader> openFrames(const std::filesystem::path& path);

/// Frames per batch of loadFrames.
constexpr std::size_t kFrameBatch = 64;

/// Frames per batch of the streamed passes (the commands' digest, seam and render passes):
/// kFrameBatch of 320 x 240 (19.7 MB of RGBA), and as many larger frames as fit the same bytes
/// (at least one): a streamed render holds up to five batches, which at 64 frames of 854 x 480
/// would be 525 MB.
constexpr std::size_t kStreamBatchBytes = kFrameBatch * 320 * 240 * 4;
constexpr std::size_t streamBatchFrames(int width, int height) {
  const std::size_t frame = std::size_t(width) * std::size_t(height) * 4;
  return frame == 0 ? kFrameBatch
                    : std::max<std::size_t>(1, std::min(kFrameBatch, kStreamBatchBytes / frame));
}

/// Called after each batch: frames read so far, frames declared.
using FrameProgress = std::function<void(std::size_t read, std::size_t declared)>;

/// Every frame of `path`, read batch by batch through openFrames.
FrameStack loadFrames(const std::filesystem::path& path, const FrameProgress& progress = {});

}  // namespace ukfpano::media
