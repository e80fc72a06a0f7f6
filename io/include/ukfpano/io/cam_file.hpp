#pragma once
/// ESE650 camera files (matio): `cam` H x W x 3 x K uint8 (row, column, RGB, frame; MATLAB
/// column-major) and `ts` 1 x K double, Unix seconds on the camera clock.
#include <cstdint>
#include <filesystem>
#include <vector>

namespace ukfpano::io {

/// Frames as RGBA (alpha 255), frame-major then row-major (render::FrameStack's layout).
struct CameraFrames {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;
  std::vector<double> ts;
};

/// Throws InputError for a missing file or variable, a `cam` that is not uint8 H x W x 3 x K,
/// a frame count that differs from `ts`, or timestamps that are not finite and increasing.
CameraFrames loadCameraFile(const std::filesystem::path& path);

/// Writes the same format (zlib-compressed MAT 5), atomically.
void writeCameraFile(const std::filesystem::path& path, const CameraFrames& frames);

}  // namespace ukfpano::io
