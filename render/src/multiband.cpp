#include "ukfpano/render/multiband.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>

#include "ukfpano/core/ensure.hpp"

namespace ukfpano::render {

int bandCount(int frame_width, int frame_height) {
  UKFPANO_ENSURE(frame_width > 0 && frame_height > 0);
  const int floor_log2 = std::bit_width(unsigned(std::min(frame_width, frame_height))) - 1;
  return std::clamp(floor_log2 - 2, 1, kMaxBands);
}

PanoramaSpec levelPanorama(const PanoramaSpec& pano, int k) {
  PanoramaSpec level = pano;
  level.width = levelSize(pano.width, k);
  level.height = levelSize(pano.height, k);
  return level;
}

BandLayout bandLayout(const CameraModel& camera, std::size_t capacity) {
  BandLayout l;
  l.levels = bandCount(camera.width, camera.height);
  l.capacity = capacity;
  for (std::size_t k = 0; k < std::size_t(l.levels); ++k) {
    l.size[k] = {levelSize(camera.width, int(k)), levelSize(camera.height, int(k))};
    l.texels[k] = std::size_t(l.size[k].x) * std::size_t(l.size[k].y);
    l.level_base[k] = l.frame_texels;
    l.frame_texels += l.texels[k];
  }
  return l;
}

float bandMargin(const PanoramaSpec& level, const CameraModel& camera, int k) {
  if (k == 0) return 0.0f;
  // Frame pixels per level pixel at the frame's focal length (2 pi / W_k rad per pixel).
  return 2.0f * camera.fx * 2.0f * 3.14159265f / float(level.width);
}

CameraModel marginCamera(const CameraModel& camera, float margin) {
  const int grow = int(std::ceil(margin));
  CameraModel c = camera;
  c.width += 2 * grow;
  c.height += 2 * grow;
  c.cx += float(grow);
  c.cy += float(grow);
  return c;
}

namespace {

/// An RGBA float image, channels interleaved (the loops run over 4 w floats a row).
/// Resized in place: the pyramid's images are thread-local scratch reused frame after frame (a
/// fresh allocation per frame costs its page faults every time).
struct FloatImage {
  int width = 0, height = 0;
  std::vector<float> v;
  void resize(int w, int h) {
    width = w;
    height = h;
    v.resize(std::size_t(w) * std::size_t(h) * 4);
  }
  float* row(int y) { return v.data() + std::size_t(y) * std::size_t(width) * 4; }
  const float* row(int y) const { return v.data() + std::size_t(y) * std::size_t(width) * 4; }
};

/// The centred binomial [1 3 3 1] / 8 at half the resolution along x then y (edges clamped):
/// coarse pixel i takes fine pixels 2i - 1 .. 2i + 2.
void reduce(const FloatImage& src, FloatImage& tmp, std::vector<float>& padded, FloatImage& dst) {
  const int dw = levelSize(src.width, 1), dh = levelSize(src.height, 1);
  tmp.resize(dw, src.height);
  padded.resize(std::size_t(2 * dw + 2) * 4);
  for (int y = 0; y < src.height; ++y) {
    // padded[j] = src[clamp(j - 1)]: the row with one clamped pixel before and enough after.
    const float* s = src.row(y);
    for (int j = 0; j < 2 * dw + 2; ++j) {
      const int x = std::clamp(j - 1, 0, src.width - 1);
      for (int c = 0; c < 4; ++c) padded[std::size_t(j) * 4 + std::size_t(c)] = s[x * 4 + c];
    }
    float* d = tmp.row(y);
    for (int i = 0; i < dw; ++i)
      for (int c = 0; c < 4; ++c) {
        const float* p = padded.data() + std::size_t(2 * i) * 4 + std::size_t(c);
        d[i * 4 + c] = (p[0] + 3.0f * p[4] + 3.0f * p[8] + p[12]) * 0.125f;
      }
  }
  dst.resize(dw, dh);
  const std::size_t n = std::size_t(dw) * 4;
  for (int i = 0; i < dh; ++i) {
    const float* r0 = tmp.row(std::clamp(2 * i - 1, 0, src.height - 1));
    const float* r1 = tmp.row(std::min(2 * i, src.height - 1));
    const float* r2 = tmp.row(std::min(2 * i + 1, src.height - 1));
    const float* r3 = tmp.row(std::min(2 * i + 2, src.height - 1));
    float* d = dst.row(i);
    for (std::size_t j = 0; j < n; ++j)
      d[j] = (r0[j] + 3.0f * r1[j] + 3.0f * r2[j] + r3[j]) * 0.125f;
  }
}

/// Largest value of the colour channels of `level` (alpha ignored; every value is >= 0).
float largestValue(const FloatImage& level) {
  float m = 0.0f;
  const std::size_t n = level.v.size();
  for (std::size_t j = 0; j < n; j += 4)
    m = std::max({m, level.v[j], level.v[j + 1], level.v[j + 2]});
  return m;
}

/// Each texel's colour times `to_unit` (1 / the frame's scale) as 10-bit UNORM, rounded to
/// nearest (+0.5, then a truncating conversion of a value >= 0: branch-free, so the loop
/// vectorises; lround would be a library call per value).
void quantise(const FloatImage& level, float to_unit, BandTexel* out) {
  const std::size_t texels = level.v.size() / 4;
  const float* v = level.v.data();
  const float k = to_unit * float(kBandTexelMax);
  for (std::size_t j = 0; j < texels; ++j) {
    std::uint32_t packed = 0;
    for (int c = 0; c < 3; ++c) {
      const auto r =
          std::clamp(std::int32_t(v[4 * j + std::size_t(c)] * k + 0.5f), 0, kBandTexelMax);
      packed |= std::uint32_t(r) << (10 * c);
    }
    out[j] = packed;
  }
}

}  // namespace

float buildBandPyramid(const std::uint8_t* rgba, const CameraModel& camera,
                       const BandCompensation& compensation, const BandLayout& layout,
                       std::size_t slot, BandTexel* buffer) {
  UKFPANO_ENSURE(slot < layout.capacity);
  std::memcpy(buffer + layout.texel(0, slot), rgba, layout.texels[0] * sizeof(BandTexel));
  return buildBandLevels(rgba, camera, compensation, layout, slot, buffer);
}

float buildBandLevels(const std::uint8_t* rgba, const CameraModel& camera,
                      const BandCompensation& compensation, const BandLayout& layout,
                      std::size_t slot, BandTexel* buffer) {
  UKFPANO_ENSURE(slot < layout.capacity);
  if (layout.levels == 1) return 0.0f;
  const int w = camera.width, h = camera.height;
  const std::size_t n = std::size_t(w) * std::size_t(h) * 4;
  struct Scratch {
    std::array<FloatImage, kMaxBands> g;
    FloatImage tmp;
    std::vector<float> padded;
  };
  thread_local Scratch scratch;
  auto& g = scratch.g;
  g[0].resize(w, h);
  for (std::size_t j = 0; j < n; ++j) g[0].v[j] = float(rgba[j]) * (1.0f / 255.0f);
  if (compensation.enabled) {
    const float v_scale = vignettingScale(camera);
    for (int y = 0; y < h; ++y) {
      float* r = g[0].row(y);
      for (int x = 0; x < w; ++x) {
        const float V = vignettingFactor(camera, compensation.vignetting, v_scale,
                                         glm::vec2(float(x), float(y)));
        const glm::vec3 k = compensation.inv_gain / V;
        for (int c = 0; c < 3; ++c) r[x * 4 + c] *= k[c];
      }
    }
  }
  float scale = 0.0f;
  for (std::size_t k = 1; k < std::size_t(layout.levels); ++k) {
    reduce(g[k - 1], scratch.tmp, scratch.padded, g[k]);
    scale = std::max(scale, largestValue(g[k]));
  }
  const float to_unit = scale > 0.0f ? 1.0f / scale : 0.0f;
  for (int k = 1; k < layout.levels; ++k)
    quantise(g[std::size_t(k)], to_unit, buffer + layout.texel(k, slot));
  return scale;
}

void collapseBands(std::span<std::vector<glm::vec4>> levels, const PanoramaSpec& pano) {
  const int K = int(levels.size());
  for (int k = 0; k < K; ++k) {
    const PanoramaSpec l = levelPanorama(pano, k);
    UKFPANO_ENSURE(levels[std::size_t(k)].size() ==
                   std::size_t(bandSumSets(k)) * std::size_t(l.width) * std::size_t(l.height));
  }
  for (int k = K - 1; k >= 0; --k) {
    const PanoramaSpec fine = levelPanorama(pano, k), coarse = levelPanorama(pano, k + 1);
    const std::size_t fine_pixels = std::size_t(fine.width) * std::size_t(fine.height);
    std::vector<glm::vec4>& f = levels[std::size_t(k)];
    for (int y = 0; y < fine.height; ++y)
      for (int x = 0; x < fine.width; ++x) {
        const std::size_t i = std::size_t(y) * std::size_t(fine.width) + std::size_t(x);
        glm::vec3 rgb = bandMean(f[i]);
        if (k + 1 < K) {
          // Rows clamp; columns wrap (both projections span 360 deg of longitude).
          const std::vector<glm::vec4>& c = levels[std::size_t(k) + 1];
          const float py = expandCoordinate(y, fine.height, coarse.height);
          const float fy = std::floor(py);
          const float ty = py - fy;
          const int y0 = std::clamp(int(fy), 0, coarse.height - 1);
          const int y1 = std::clamp(int(fy) + 1, 0, coarse.height - 1);
          const float px = expandCoordinate(x, fine.width, coarse.width);
          const float fx = std::floor(px);
          const float tx = px - fx;
          int x0 = int(fx), x1 = int(fx) + 1;
          if (x0 < 0) x0 += coarse.width;
          if (x1 >= coarse.width) x1 -= coarse.width;
          const auto at = [&](int cx, int cy) {
            return bandMean(c[std::size_t(cy) * std::size_t(coarse.width) + std::size_t(cx)]);
          };
          const glm::vec3 top = glm::mix(at(x0, y0), at(x1, y0), tx);
          const glm::vec3 bottom = glm::mix(at(x0, y1), at(x1, y1), tx);
          rgb += glm::mix(top, bottom, ty);
        }
        if (k > 0) rgb -= bandMean(f[fine_pixels + i]);  // the residual the finer level expands
        f[i] = glm::vec4(rgb * f[i].w, f[i].w);
      }
  }
}

}  // namespace ukfpano::render
