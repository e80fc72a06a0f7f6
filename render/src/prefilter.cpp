#include "ukfpano/render/prefilter.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "parallel.hpp"
#include "ukfpano/filter/ensure.hpp"

namespace ukfpano::render {

void sharpenFrames(FrameStack& frames, float amount, unsigned threads) {
  UKFPANO_ENSURE(amount >= 0.0f && amount < 0.5f);
  if (amount == 0.0f || frames.count() == 0) return;
  const int w = frames.width, h = frames.height;
  const float centre = 1.0f + 2.0f * amount;
  parallelFor(frames.count(), threads, [&](std::size_t k) {
    std::vector<float> rows(std::size_t(w) * h * 3);
    std::uint8_t* f = frames.frame(k);
    auto px = [&](int x, int y) { return f + (std::size_t(y) * w + x) * 4; };
    for (int y = 0; y < h; ++y)  // horizontal pass into floats
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c)
          rows[(std::size_t(y) * w + x) * 3 + c] =
              centre * px(x, y)[c] -
              amount * (px(std::max(x - 1, 0), y)[c] + px(std::min(x + 1, w - 1), y)[c]);
    for (int y = 0; y < h; ++y) {  // vertical pass back to 8 bits
      const float* up = &rows[std::size_t(std::max(y - 1, 0)) * w * 3];
      const float* mid = &rows[std::size_t(y) * w * 3];
      const float* down = &rows[std::size_t(std::min(y + 1, h - 1)) * w * 3];
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c) {
          const int i = x * 3 + c;
          const float v = centre * mid[i] - amount * (up[i] + down[i]);
          px(x, y)[c] = std::uint8_t(std::lround(std::clamp(v, 0.0f, 255.0f)));
        }
    }
  });
}

}  // namespace ukfpano::render
