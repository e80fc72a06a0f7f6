#pragma once
/// The grey pyramid level of the time-offset search (time_offset.cpp, FrameDigest).
#include <cstdint>
#include <vector>

namespace ukfpano::align::detail {

/// Luma (0.299 R + 0.587 G + 0.114 B) averaged over factor x factor blocks of an RGBA frame,
/// (width / factor) x (height / factor), row-major; the remainder rows and columns dropped.
inline std::vector<float> greyLevel(const std::uint8_t* rgba, int width, int height, int factor) {
  const int w = width / factor, h = height / factor;
  std::vector<float> g(std::size_t(w) * std::size_t(h), 0.0f);
  for (int y = 0; y < h * factor; ++y)
    for (int x = 0; x < w * factor; ++x) {
      const std::uint8_t* p = rgba + (std::size_t(y) * std::size_t(width) + std::size_t(x)) * 4;
      g[std::size_t(y / factor) * std::size_t(w) + std::size_t(x / factor)] +=
          0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2];
    }
  for (float& v : g) v /= float(factor * factor);
  return g;
}

}  // namespace ukfpano::align::detail
