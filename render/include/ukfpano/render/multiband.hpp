#pragma once
/// Multi-band blending (Burt and Adelson 1983, "A multiresolution spline with application to
/// image mosaics", ACM TOG 2(4)) in the renderer's inverse-mapping shape
/// (docs/rendering.md#multi-band-blending). Each frame is split on the CPU into a Laplacian
/// pyramid in frame space (eq. 1-3 of the paper with a centred binomial kernel); band k is
/// composited at panorama level k (a panorama ceil(W / 2^k) x ceil(H / 2^k)) from level k of
/// every frame, weighted by a seam mask whose transition widens with the band; the bands are
/// collapsed in panorama space (eq. 4). The GPU (shaders/composite.comp with kBlend 2,
/// shaders/collapse.comp) and the CPU reference (cpu_renderer.cpp) run the same math from the
/// same quantised pyramid texels.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>
#include <span>
#include <vector>

#include "ukfpano/render/geometry.hpp"
#include "ukfpano/render/photometric.hpp"

namespace ukfpano::render {

/// Most bands of a pyramid; bandCount() stays within [1, kMaxBands].
inline constexpr int kMaxBands = 6;

/// The band count for frames of w x h pixels: floor(log2(min(w, h))) - 2, clamped to
/// [1, kMaxBands] (320 x 240: 5, the coarsest frame level 20 x 15 pixels). The one place of
/// this rule.
int bandCount(int frame_width, int frame_height);

/// Size of level k of an image of `size` pixels along one axis: ceil(size / 2^k).
inline int levelSize(int size, int k) { return (size + (1 << k) - 1) >> k; }

/// Level k of a panorama: ceil(W / 2^k) x ceil(H / 2^k), same projection. Its pixel centres
/// are those of an ordinary panorama of that size, so every level is rendered by the same
/// binning and shader as level 0 (each level wraps at +-180 deg on its own).
PanoramaSpec levelPanorama(const PanoramaSpec& pano, int k);

/// One quantised pyramid texel, A2B10G10R10_SNORM_PACK32: red in bits 0-9, green in 10-19,
/// blue in 20-29 (alpha 0), each the value over its frame's scale (buildBandPyramid's result)
/// as a 10-bit SNORM integer in [-kBandTexelMax, kBandTexelMax]. One 32-bit word a texel:
/// llvmpipe loads a texel buffer a word per lane at a time, so a 64-bit texel cost a second
/// load per tap. The scale is the largest magnitude in the frame's pyramid, so the step is
/// scale / 511: under half an 8-bit level for an uncompensated frame, whose values lie in
/// [-1, 1].
using BandTexel = std::uint32_t;
inline constexpr int kBandTexelMax = 511;
/// The texel's value over its frame's scale, as a SNORM fetch returns it: the shader's decode.
inline glm::vec3 decodeBandTexel(BandTexel t) {
  const auto channel = [t](int c) {
    const int raw = int((t >> (10 * c)) & 0x3ffu);
    return std::max(float(raw >= 512 ? raw - 1024 : raw) / float(kBandTexelMax), -1.0f);
  };
  return {channel(0), channel(1), channel(2)};
}

/// Where the levels of a frame's pyramid live in a batch buffer holding `capacity` frames:
/// level-major (level 0 of every frame, then level 1 of every frame, ...), each level row-major.
struct BandLayout {
  int levels = 1;
  std::array<glm::ivec2, kMaxBands> size{};         ///< level sizes in pixels
  std::array<std::size_t, kMaxBands> texels{};      ///< size.x * size.y
  std::array<std::size_t, kMaxBands> level_base{};  ///< first texel of the level, per frame slot
  std::size_t frame_texels = 0;                     ///< all levels of one frame (about 4/3 w h)
  std::size_t capacity = 0;
  /// First texel of level k of the frame in batch slot `slot`.
  std::size_t texel(int k, std::size_t slot) const {
    return capacity * level_base[std::size_t(k)] + slot * texels[std::size_t(k)];
  }
  std::size_t totalTexels() const { return capacity * frame_texels; }
};
BandLayout bandLayout(const CameraModel& camera, std::size_t capacity);

/// Frame-space compensation applied to each pixel before it enters the bands: the pixel at
/// (x, y) becomes c * inv_gain / V(x, y) (the feather path applies the same factor per sample).
struct BandCompensation {
  bool enabled = false;
  glm::vec3 inv_gain{1.0f};
  Vignetting vignetting;
};

/// The blur `a` of [a, 1 - 2a, a] that the pyramid applies to G_{k+1} before expanding it into
/// L_k (buildBandPyramid), for panoramas like `pano`. The panorama's collapse expands level
/// k + 1 after the shader sampled it bilinearly from the frame's level k + 1: two linear
/// interpolations where the frame's own collapse has one, i.e. a tent of the panorama level's
/// pixel instead of the frame level's. Their variances differ by (4 s^2 - 1) / 6 level-k frame
/// pixels^2, s the panorama pixel in frame pixels (at the equator), so G_{k+1} is blurred by
/// that much (variance 2a in level-(k+1) pixels) and the collapse gives back what the frame
/// held: a = max(0, (4 s^2 - 1) / 48); 0 where the panorama is at least twice as fine as the
/// frame. At 2048 wide (s = 0.85) a = 0.039: measured best near 0.04-0.055.
float bandResamplingBlur(const PanoramaSpec& pano, const CameraModel& camera);

/// The Laplacian pyramid of one RGBA8 frame (alpha ignored) into `buffer` at slot `slot` of
/// `layout`: G_0 the frame (compensated), G_{k+1} = REDUCE(G_k) with the separable centred
/// binomial kernel [1 3 3 1] / 8 (edges clamped), L_k = G_k - EXPAND(B G_{k+1}) with EXPAND
/// the bilinear upsampling that is REDUCE's transpose for even sizes and B the blur
/// [blur, 1 - 2 blur, blur] (bandResamplingBlur), L_{K-1} = G_{K-1} (Burt-Adelson eq. 1-3).
/// Each texel is quantised to BandTexel. Returns the frame's scale, the largest magnitude of
/// its pyramid (0 for a black frame): a texel's decoded value times it is the band's value.
/// Vectorised loops; thread-safe per slot.
float buildBandPyramid(const std::uint8_t* rgba, const CameraModel& camera,
                       const BandCompensation& compensation, float blur, const BandLayout& layout,
                       std::size_t slot, BandTexel* buffer);

/// Band k's seam mask: a frame's weight is featherWeight^p_k with p_k = 2^bandSquarings(k)
/// = 8 / 2^k: a softmax over log feather weights whose temperature doubles per band. The
/// finest band follows the frame that sees a pixel best through a seam a few pixels wide; band
/// 3 weighs as feather does; the coarsest (p = 1 / 2 at K = 5) averages more widely than
/// feather, which is what evens out exposure differences.
inline constexpr int kFinestBandSquarings = 3;
/// log2 p_k: squarings of the weight (negative: square roots).
inline int bandSquarings(int k) { return kFinestBandSquarings - k; }
/// featherWeight^p_k by repeated squaring or square roots (shaders/composite.comp's bandWeight,
/// the same float operations), from max(w, 2^-(120 / max(p, 1))): the floor keeps every
/// sample's weight a normal float (>= 2^-120), so a pixel that a frame covers never has a sum
/// of weights of zero, and the weights stay continuous.
inline float bandWeight(float feather_weight, int squarings) {
  float v = std::max(feather_weight, std::ldexp(1.0f, -(120 >> std::max(squarings, 0))));
  for (int i = 0; i < squarings; ++i) v *= v;
  for (int i = 0; i < -squarings; ++i) v = std::sqrt(v);
  return v;
}
/// Coarse levels also take samples up to this far outside a frame (level-0 frame pixels), at
/// the weight floor, so that a coarse pixel whose centre lies just beyond the covered area
/// still holds the colour there and the collapse does not darken the coverage border: twice
/// the pixel of `level` (levelPanorama(pano, k)) in frame pixels at the frame's focal length;
/// 0 at level 0, whose coverage is feather's.
float bandMargin(const PanoramaSpec& level, const CameraModel& camera, int k);
/// insideFrame widened by `margin` frame pixels on every side (margin 0: insideFrame).
inline bool insideFrameMargin(const CameraModel& cam, glm::vec2 uv, float margin) {
  return uv.x >= -0.5f - margin && uv.x <= float(cam.width) - 0.5f + margin &&
         uv.y >= -0.5f - margin && uv.y <= float(cam.height) - 0.5f + margin;
}
/// The camera that binning sees for a level with `margin`: the frame grown by ceil(margin)
/// pixels on every side (principal point shifted with it), so the tile lists hold the frames
/// whose margin reaches a tile.
CameraModel marginCamera(const CameraModel& camera, float margin);
/// Level k of a frame's uv (level-0 pixels): (uv + 0.5) size_k / size_0 - 0.5 per axis.
inline glm::vec2 levelCoordinate(glm::vec2 uv, glm::ivec2 frame, glm::ivec2 level) {
  return (uv + 0.5f) * (glm::vec2(level) / glm::vec2(frame)) - 0.5f;
}

/// A level pixel's running sums are those of feather: rgb = sum(w_k c), a = sum(w_k), w_k the
/// band weight; its value is rgb / a (0 where a = 0: no sample).
inline glm::vec3 bandMean(const glm::vec4& sums) {
  return sums.w > 0.0f ? glm::vec3(sums) / sums.w : glm::vec3(0.0f);
}

/// The collapse (Burt-Adelson eq. 4): from the coarsest level down, level k's mean plus the
/// bilinear EXPAND of the collapsed level k + 1's means (wrapping in x: both projections span
/// 360 deg of longitude; clamped in y), stored back as sums (times level k's sum of weights),
/// in place in `levels` (level sizes of levelPanorama). The result is bandMean of level 0
/// (clamped to [0, 1] on output); alpha from level 0's coverage. shaders/collapse.comp's math.
void collapseBands(std::span<std::vector<glm::vec4>> levels, const PanoramaSpec& pano);

/// Bilinear position in the coarse level of a fine-level pixel centre along one axis:
/// (i + 0.5) coarse / fine - 0.5.
inline float expandCoordinate(int i, int fine, int coarse) {
  return (float(i) + 0.5f) * (float(coarse) / float(fine)) - 0.5f;
}

}  // namespace ukfpano::render
