#pragma once
/// Image dimensions from the file header, read before any decoder allocates pixels: a few
/// corrupt header bytes can otherwise ask OpenCV for gigabytes (found by fuzzing).
#include <filesystem>

namespace ukfpano::media {

struct ImageHeader {
  std::uint64_t width = 0;
  std::uint64_t height = 0;
};

/// Largest image readImage decodes: 2^27 pixels (16384 x 8192, 512 MiB as RGBA).
inline constexpr std::uint64_t kMaxImagePixels = 1ull << 27;

/// PNG (IHDR), JPEG (first SOF marker) or TIFF (first directory, libtiff). Throws
/// io::InputError for any other content or a header that cannot be read.
ImageHeader readImageHeader(const std::filesystem::path& path);

}  // namespace ukfpano::media
