#pragma once
/// ESE650 camera files (matio): `cam` H x W x 3 x K uint8 (row, column, RGB, frame; MATLAB
/// column-major) and `ts` 1 x K double, Unix seconds on the camera clock.
#include <filesystem>

#include "ukfpano/core/image.hpp"

namespace ukfpano::io {

/// The frames as RGBA (alpha 255) in a FrameStack, ts as stored. Throws InputError for a missing
/// file or variable, a `cam` that is not uint8 H x W x 3 x K, a frame count that differs from `ts`,
/// or timestamps that are not finite and increasing.
FrameStack loadCameraFile(const std::filesystem::path& path);

/// Writes the same format (zlib-compressed MAT 5), atomically.
void writeCameraFile(const std::filesystem::path& path, const FrameStack& frames);

}  // namespace ukfpano::io
