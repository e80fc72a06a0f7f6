#pragma once
/// The layout of the camera file's `cam` variable, shared by the whole-file and the streaming
/// reader: one checked shape, one planar-to-RGBA conversion.
#include <matio.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>

namespace ukfpano::io {

/// `cam` is H x W x 3 x K uint8 (row, column, RGB, frame; MATLAB column-major).
struct CamShape {
  std::size_t height = 0, width = 0, frames = 0;
  /// Bytes of one frame as stored: three column-major planes.
  std::size_t storedFrameBytes() const { return height * width * 3; }
};

/// The shape of `cam` (its header is enough), checked against `ts_count` timestamps; throws
/// InputError naming `path` for a class other than uint8, a shape other than H x W x 3 x K,
/// a frame size out of range or a frame count that differs from ts.
CamShape checkCamShape(const matvar_t* cam, const std::filesystem::path& path,
                       std::size_t ts_count);

/// One stored frame (three column-major planes, storedFrameBytes()) -> row-major RGBA, alpha 255.
void planarToRgba(const std::uint8_t* stored, const CamShape& shape, std::uint8_t* rgba);

}  // namespace ukfpano::io
