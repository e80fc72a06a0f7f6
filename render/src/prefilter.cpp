#include "ukfpano/render/prefilter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"

namespace ukfpano::render {
namespace {

/// One row through [-a, 1 + 2a, -a] along x, all four channels (contiguous loops); the first
/// and last pixel clamp.
void filterRow(const std::uint8_t* src, float* dst, std::size_t row_len, float centre,
               float amount) {
  // Interior without branches (vectorises).
  for (std::size_t i = 4; i + 4 < row_len; ++i)
    dst[i] = centre * float(src[i]) - amount * (float(src[i - 4]) + float(src[i + 4]));
  for (std::size_t c = 0; c < 4 && c < row_len; ++c) {
    const std::size_t l = c, r = row_len - 4 + c;
    dst[l] =
        centre * float(src[l]) - amount * (float(src[l]) + float(src[row_len > 4 ? l + 4 : l]));
    dst[r] =
        centre * float(src[r]) - amount * (float(src[row_len > 4 ? r - 4 : r]) + float(src[r]));
  }
}

/// Three x-filtered rows through the same kernel along y, rounded to bytes. The arguments are
/// values, not the caller's captures: a byte store may alias anything reachable by reference,
/// which kept GCC from vectorising the loop.
void combineRows(const float* up, const float* mid, const float* down, std::uint8_t* out,
                 std::size_t row_len, float centre, float amount) {
  // Rounded, then clamped as int: the same bytes as clamping the float first (v + 0.5 is the
  // same float inside [0, 255] and rounds to 0 or 255 outside), and it vectorises.
  for (std::size_t i = 0; i < row_len; ++i) {
    const float v = centre * mid[i] - amount * (up[i] + down[i]);
    out[i] = std::uint8_t(std::clamp(int(v + 0.5f), 0, 255));
  }
}

}  // namespace

void sharpenFrames(FrameStack& frames, float amount, unsigned threads) {
  UKFPANO_ENSURE(amount >= 0.0f && amount < 0.5f);
  if (amount == 0.0f || frames.count() == 0) return;
  const int w = frames.width, h = frames.height;
  const std::size_t row_len = std::size_t(w) * 4;
  const float centre = 1.0f + 2.0f * amount;
  parallelFor(frames.count(), threads, [&](std::size_t k) {
    // The x-filtered rows y - 1, y, y + 1 in a ring (row r in slot r % 3): the frame is
    // filtered in place, row y written once row y + 1 has been read, and the working set stays
    // in cache (a whole-frame float copy did not: 3x slower).
    std::array<std::vector<float>, 3> ring;
    for (auto& row : ring) row.resize(row_len);
    auto slot = [&](int y) { return ring[std::size_t(y) % 3].data(); };
    std::uint8_t* f = frames.frame(k);
    filterRow(f, slot(0), row_len, centre, amount);
    for (int y = 0; y < h; ++y) {
      if (y + 1 < h)
        filterRow(f + std::size_t(y + 1) * row_len, slot(y + 1), row_len, centre, amount);
      const float* up = slot(std::max(y - 1, 0));
      const float* mid = slot(y);
      const float* down = slot(std::min(y + 1, h - 1));
      std::uint8_t* out = f + std::size_t(y) * row_len;
      combineRows(up, mid, down, out, row_len, centre, amount);
      for (std::size_t i = 3; i < row_len; i += 4) out[i] = 255;
    }
  });
}

}  // namespace ukfpano::render
