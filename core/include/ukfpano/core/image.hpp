#pragma once
/// Plain pixel containers: what the loaders produce and the renderers consume.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace ukfpano {

/// Row-major RGBA, 8 bits per channel. Alpha 0 marks panorama pixels no frame covers.
struct Rgba8Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  ///< width * height * 4
  Rgba8Image() = default;
  Rgba8Image(int w, int h) : width(w), height(h), pixels(std::size_t(w) * std::size_t(h) * 4) {}
  std::uint8_t* at(int x, int y) { return pixels.data() + (std::size_t(y) * width + x) * 4; }
  const std::uint8_t* at(int x, int y) const {
    return pixels.data() + (std::size_t(y) * width + x) * 4;
  }
  /// Pixels with non-zero alpha (covered by some frame).
  std::size_t coveredPixels() const {
    std::size_t n = 0;
    for (std::size_t i = 3; i < pixels.size(); i += 4) n += pixels[i] != 0;
    return n;
  }
};

/// K camera frames of equal size, RGBA (alpha unused, 255), frame-major then row-major: the
/// layout of a 2-D array texture, so frames upload in one copy.
struct FrameStack {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  ///< count() * height * width * 4
  std::vector<double> ts;          ///< capture timestamps as stored (camera clock), seconds
  std::size_t count() const { return ts.size(); }
  std::size_t frameBytes() const { return std::size_t(width) * std::size_t(height) * 4; }
  const std::uint8_t* frame(std::size_t k) const { return rgba.data() + k * frameBytes(); }
  std::uint8_t* frame(std::size_t k) { return rgba.data() + k * frameBytes(); }
};

}  // namespace ukfpano
