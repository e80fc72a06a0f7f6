#pragma once
/// ESE650 camera files (matio): `cam` H x W x 3 x K uint8 (row, column, RGB, frame; MATLAB
/// column-major) and `ts` 1 x K double, Unix seconds on the camera clock.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <vector>

#include "ukfpano/core/image.hpp"

namespace ukfpano::io {

/// The frames as RGBA (alpha 255) in a FrameStack, ts as stored. Throws InputError for a missing
/// file or variable, a `cam` that is not uint8 H x W x 3 x K, a frame count that differs from `ts`,
/// or timestamps that are not finite and increasing.
FrameStack loadCameraFile(const std::filesystem::path& path);

/// The same frames as loadCameraFile, read as `cam` inflates: memory is one batch, not the
/// recording (matio's sliced read of a compressed variable inflates it again from the start for
/// every slice, so the element is inflated here with zlib, once, front to back). Opening
/// checks the file as loadCameraFile does and reads `ts`; a file whose `cam` is not stored as
/// plain uint8 data (matio converts other storage types) is read whole instead.
class CameraFileStream {
 public:
  /// Throws InputError as loadCameraFile does.
  explicit CameraFileStream(const std::filesystem::path& path);
  ~CameraFileStream();
  CameraFileStream(const CameraFileStream&) = delete;
  CameraFileStream& operator=(const CameraFileStream&) = delete;

  int width() const;
  int height() const;
  const std::vector<double>& timestamps() const;
  /// The next at most max_frames (> 0) frames, RGBA with their ts; an empty stack after the
  /// last. Throws InputError naming the frame when the compressed data is corrupt or ends early.
  FrameStack next(std::size_t max_frames);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes the same format (zlib-compressed MAT 5), atomically.
void writeCameraFile(const std::filesystem::path& path, const FrameStack& frames);

}  // namespace ukfpano::io
