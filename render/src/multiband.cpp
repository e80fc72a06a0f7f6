#include "ukfpano/render/multiband.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>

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

float bandResamplingBlur(const PanoramaSpec& pano, const CameraModel& camera) {
  // s: panorama pixels in frame pixels at the equator (2 pi / W rad at fx pixels per rad).
  const float s = camera.fx * 2.0f * 3.14159265f / float(pano.width);
  return std::max(0.0f, (4.0f * s * s - 1.0f) / 48.0f);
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

/// Bilinear taps of fine pixel i in a coarse axis (expandCoordinate), clamped.
struct Tap {
  int i0, i1;
  float t;
};
std::vector<Tap> clampedTaps(int fine, int coarse) {
  std::vector<Tap> taps(static_cast<std::size_t>(fine));
  for (int i = 0; i < fine; ++i) {
    const float p = expandCoordinate(i, fine, coarse);
    const float f = std::floor(p);
    taps[std::size_t(i)] = {std::clamp(int(f), 0, coarse - 1),
                            std::clamp(int(f) + 1, 0, coarse - 1), p - f};
  }
  return taps;
}

/// fine -= EXPAND(coarse): bilinear upsampling to fine's size, edges clamped.
void subtractExpanded(FloatImage& fine, const FloatImage& coarse, FloatImage& wide) {
  const std::vector<Tap> tx = clampedTaps(fine.width, coarse.width);
  const std::vector<Tap> ty = clampedTaps(fine.height, coarse.height);
  wide.resize(fine.width, coarse.height);
  for (int y = 0; y < coarse.height; ++y) {
    const float* s = coarse.row(y);
    float* d = wide.row(y);
    for (int x = 0; x < fine.width; ++x) {
      const Tap& t = tx[std::size_t(x)];
      for (int c = 0; c < 4; ++c)
        d[x * 4 + c] = s[t.i0 * 4 + c] + t.t * (s[t.i1 * 4 + c] - s[t.i0 * 4 + c]);
    }
  }
  const std::size_t n = std::size_t(fine.width) * 4;
  for (int y = 0; y < fine.height; ++y) {
    const Tap& t = ty[std::size_t(y)];
    const float* a = wide.row(t.i0);
    const float* b = wide.row(t.i1);
    float* d = fine.row(y);
    for (std::size_t j = 0; j < n; ++j) d[j] -= a[j] + t.t * (b[j] - a[j]);
  }
}

/// [a, 1 - 2a, a] along x then y, edges clamped (bandResamplingBlur); a = 0: src itself, no
/// copy.
const FloatImage& resamplingBlur(const FloatImage& src, float a, FloatImage& tmp, FloatImage& dst) {
  if (a == 0.0f) return src;
  tmp.resize(src.width, src.height);
  dst.resize(src.width, src.height);
  const float c0 = 1.0f - 2.0f * a;
  for (int y = 0; y < src.height; ++y) {
    const float* s = src.row(y);
    float* d = tmp.row(y);
    for (int x = 0; x < src.width; ++x) {
      const int l = std::max(x - 1, 0), r = std::min(x + 1, src.width - 1);
      for (int c = 0; c < 4; ++c)
        d[x * 4 + c] = a * (s[l * 4 + c] + s[r * 4 + c]) + c0 * s[x * 4 + c];
    }
  }
  const std::size_t n = std::size_t(src.width) * 4;
  for (int y = 0; y < src.height; ++y) {
    const float* a0 = tmp.row(std::max(y - 1, 0));
    const float* b = tmp.row(y);
    const float* c = tmp.row(std::min(y + 1, src.height - 1));
    float* d = dst.row(y);
    for (std::size_t j = 0; j < n; ++j) d[j] = a * (a0[j] + c[j]) + c0 * b[j];
  }
  return dst;
}

/// Largest magnitude of the colour channels of `level` (alpha ignored).
float largestMagnitude(const FloatImage& level) {
  float m = 0.0f;
  const std::size_t n = level.v.size();
  for (std::size_t j = 0; j < n; j += 4)
    m = std::max({m, std::abs(level.v[j]), std::abs(level.v[j + 1]), std::abs(level.v[j + 2])});
  return m;
}

/// Each texel's colour times `to_unit` (1 / the frame's scale) as 10-bit SNORM, rounded half
/// away from zero (copysign, then a truncating conversion: branch-free, so the loop
/// vectorises; lround would be a library call per value).
void quantise(const FloatImage& level, float to_unit, BandTexel* out) {
  const std::size_t texels = level.v.size() / 4;
  const float* v = level.v.data();
  const float k = to_unit * float(kBandTexelMax);
  for (std::size_t j = 0; j < texels; ++j) {
    std::uint32_t packed = 0;
    for (int c = 0; c < 3; ++c) {
      const float x = v[4 * j + std::size_t(c)] * k;
      const auto r =
          std::clamp(std::int32_t(x + std::copysign(0.5f, x)), -kBandTexelMax, kBandTexelMax);
      packed |= (std::uint32_t(r) & 0x3ffu) << (10 * c);
    }
    out[j] = packed;
  }
}

}  // namespace

float buildBandPyramid(const std::uint8_t* rgba, const CameraModel& camera,
                       const BandCompensation& compensation, float blur, const BandLayout& layout,
                       std::size_t slot, BandTexel* buffer) {
  UKFPANO_ENSURE(slot < layout.capacity);
  const int w = camera.width, h = camera.height;
  struct Scratch {
    std::array<FloatImage, kMaxBands> g;
    FloatImage tmp, blurred, wide;
    std::vector<float> padded;
  };
  thread_local Scratch scratch;
  auto& g = scratch.g;
  g[0].resize(w, h);
  const std::size_t n = std::size_t(w) * std::size_t(h) * 4;
  for (std::size_t j = 0; j < n; ++j) g[0].v[j] = float(rgba[j]) * (1.0f / 255.0f);
  if (compensation.enabled) {
    const float scale = vignettingScale(camera);
    for (int y = 0; y < h; ++y) {
      float* r = g[0].row(y);
      for (int x = 0; x < w; ++x) {
        const float V =
            vignettingFactor(camera, compensation.vignetting, scale, glm::vec2(float(x), float(y)));
        const glm::vec3 k = compensation.inv_gain / V;
        for (int c = 0; c < 3; ++c) r[x * 4 + c] *= k[c];
      }
    }
  }
  for (std::size_t k = 1; k < std::size_t(layout.levels); ++k)
    reduce(g[k - 1], scratch.tmp, scratch.padded, g[k]);
  for (std::size_t k = 0; k + 1 < std::size_t(layout.levels); ++k)
    subtractExpanded(g[k], resamplingBlur(g[k + 1], blur, scratch.tmp, scratch.blurred),
                     scratch.wide);
  float scale = 0.0f;
  for (int k = 0; k < layout.levels; ++k)
    scale = std::max(scale, largestMagnitude(g[std::size_t(k)]));
  const float to_unit = scale > 0.0f ? 1.0f / scale : 0.0f;
  for (int k = 0; k < layout.levels; ++k)
    quantise(g[std::size_t(k)], to_unit, buffer + layout.texel(k, slot));
  return scale;
}

void collapseBands(std::span<std::vector<glm::vec4>> levels, const PanoramaSpec& pano) {
  for (int k = int(levels.size()) - 2; k >= 0; --k) {
    const PanoramaSpec fine = levelPanorama(pano, k), coarse = levelPanorama(pano, k + 1);
    std::vector<glm::vec4>& f = levels[std::size_t(k)];
    const std::vector<glm::vec4>& c = levels[std::size_t(k) + 1];
    UKFPANO_ENSURE(f.size() == std::size_t(fine.width) * std::size_t(fine.height));
    UKFPANO_ENSURE(c.size() == std::size_t(coarse.width) * std::size_t(coarse.height));
    for (int y = 0; y < fine.height; ++y) {
      // Rows clamp; columns wrap (both projections span 360 deg of longitude).
      const float py = expandCoordinate(y, fine.height, coarse.height);
      const float fy = std::floor(py);
      const float ty = py - fy;
      const int y0 = std::clamp(int(fy), 0, coarse.height - 1);
      const int y1 = std::clamp(int(fy) + 1, 0, coarse.height - 1);
      for (int x = 0; x < fine.width; ++x) {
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
        glm::vec4& p = f[std::size_t(y) * std::size_t(fine.width) + std::size_t(x)];
        p = glm::vec4((bandMean(p) + glm::mix(top, bottom, ty)) * p.w, p.w);
      }
    }
  }
}

}  // namespace ukfpano::render
