#include "ukfpano/render/prefilter.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"

namespace ukfpano::render {

void sharpenFrames(FrameStack& frames, float amount, unsigned threads) {
  UKFPANO_ENSURE(amount >= 0.0f && amount < 0.5f);
  if (amount == 0.0f || frames.count() == 0) return;
  const int w = frames.width, h = frames.height;
  const std::size_t row_len = std::size_t(w) * 4;  // all four channels: contiguous loops
  const float centre = 1.0f + 2.0f * amount;
  parallelFor(frames.count(), threads, [&](std::size_t k) {
    std::vector<float> horiz(row_len * h);
    std::uint8_t* f = frames.frame(k);
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* src = f + y * row_len;
      float* dst = horiz.data() + y * row_len;
      // Interior without branches (vectorises); the first and last pixel clamp.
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
    for (int y = 0; y < h; ++y) {
      const float* up = horiz.data() + std::size_t(std::max(y - 1, 0)) * row_len;
      const float* mid = horiz.data() + std::size_t(y) * row_len;
      const float* down = horiz.data() + std::size_t(std::min(y + 1, h - 1)) * row_len;
      std::uint8_t* out = f + y * row_len;
      for (std::size_t i = 0; i < row_len; ++i) {
        const float v = centre * mid[i] - amount * (up[i] + down[i]);
        out[i] = std::uint8_t(std::clamp(v, 0.0f, 255.0f) + 0.5f);
      }
      for (std::size_t i = 3; i < row_len; i += 4) out[i] = 255;
    }
  });
}

}  // namespace ukfpano::render
