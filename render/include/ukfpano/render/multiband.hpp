#pragma once
/// Multi-band blending (Burt and Adelson 1983, "A multiresolution spline with application to
/// image mosaics", ACM TOG 2(4)) in the renderer's inverse-mapping shape
/// (docs/rendering.md#multi-band-blending). Each frame is reduced on the CPU into a Gaussian
/// pyramid in frame space (eq. 1 of the paper with a centred binomial kernel). Panorama level 0
/// is the feather composite of the frames themselves; each coarser level k (a panorama
/// ceil(W / 2^k) x ceil(H / 2^k)) composites level k of every frame twice, with band k's seam
/// weights and with band k - 1's. Band k of the result is level k's blend minus the EXPAND of
/// level k + 1's blend with band k's weights, and the bands are collapsed in panorama space
/// (eq. 4): the Laplacian is taken after the resampling, so a frame alone collapses back to its
/// feather render. The GPU (shaders/composite.comp with kBlend 1 for level 0 and 2 for the
/// others, shaders/collapse.comp) and the CPU reference (cpu_renderer.cpp) run the same math
/// from the same texels.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>
#include <span>
#include <vector>

#include "ukfpano/core/ensure.hpp"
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

/// One texel of a pyramid's levels k >= 1, A2B10G10R10_UNORM_PACK32: red in bits 0-9, green
/// in 10-19, blue in 20-29 (alpha 0), each the value over its frame's scale (buildBandPyramid's
/// result) as a 10-bit UNORM integer in [0, kBandTexelMax]. One 32-bit word a texel: llvmpipe
/// loads a texel buffer a word per lane at a time, so a 64-bit texel cost a second load per
/// tap. The step is scale / 1023: at most a quarter of an 8-bit level for an uncompensated
/// frame, whose values lie in [0, 1]. Level 0 holds the
/// frame's RGBA8 texels in the same words (the feather pass reads them through an
/// R8G8B8A8_UNORM view of the same buffer).
using BandTexel = std::uint32_t;
static_assert(sizeof(BandTexel) == 4, "level 0 holds an RGBA8 texel per word");
inline constexpr int kBandTexelMax = 1023;
/// The texel's value over its frame's scale, as a UNORM fetch returns it: the shader's decode.
inline glm::vec3 decodeBandTexel(BandTexel t) {
  const auto channel = [t](int c) {
    return float((t >> (10 * c)) & 0x3ffu) / float(kBandTexelMax);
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

/// One RGBA8 frame's pyramid into `buffer` at slot `slot` of `layout`: level 0 the frame's
/// RGBA8 texels as they are (the feather pass reads them and compensates per sample), levels
/// k >= 1 as buildBandLevels writes them. Returns buildBandLevels' scale.
float buildBandPyramid(const std::uint8_t* rgba, const CameraModel& camera,
                       const BandCompensation& compensation, const BandLayout& layout,
                       std::size_t slot, BandTexel* buffer);

/// Levels k >= 1 of one RGBA8 frame's pyramid into `buffer` at slot `slot` of `layout`, level
/// 0 left untouched (the CPU reference samples the frame itself there): the Gaussian levels
/// G_k of the compensated frame G_0, G_{k+1} = REDUCE(G_k) with the separable centred binomial
/// kernel [1 3 3 1] / 8 (edges clamped; Burt-Adelson eq. 1), each quantised to BandTexel.
/// Returns the frame's scale, the largest value of its levels k >= 1 (0 for a black frame, or
/// with one level): a texel's decoded value times it is the level's value. Vectorised loops;
/// thread-safe per slot.
float buildBandLevels(const std::uint8_t* rgba, const CameraModel& camera,
                      const BandCompensation& compensation, const BandLayout& layout,
                      std::size_t slot, BandTexel* buffer);

/// Band k's seam mask: a frame's weight is featherWeight^p_k with p_k = 2^bandSquarings(k)
/// = 1 / 2^k: a softmax over log feather weights whose temperature doubles per band. Band 0
/// weighs as feather does (level 0 is the feather pass); the coarser bands average more widely,
/// which is what evens out exposure differences. Measured on set 8 against p_k = 2^(s - k) for
/// s = -1..3 (docs/rendering.md#multi-band-blending): s = 0 was best on clean and
/// exposure-perturbed frames, and on frames with 0.1 deg rotation errors.
constexpr int bandSquarings(int k) { return -k; }
// Level 0 is rendered by the feather pass, so band 0 must weigh as feather does; a level's
// second set of sums weighs with bandSquarings(k) + 1, band k - 1's exponent for every k.
static_assert(bandSquarings(0) == 0);
/// The least band weight, taken after the square roots: a pixel that a frame covers never has
/// a sum of weights of zero, and the weights stay continuous. A sample of feather weight 0 (on
/// the frame's border, or in the margin outside it, bandMargin) weighs just this at every
/// level; floored before the roots it weighed 2^(-120 p_k), 2^-7.5 at band 4, and the margin's
/// clamped texels moved set 8's clean Blue Marble panorama by 0.32 dB (docs/rendering.md).
inline constexpr float kBandWeightFloor = 0x1p-120f;
/// Every band weight is scaled by this power of two, which changes no mean (the scaling is
/// exact) but keeps a weighted colour c w a normal float for every texel value c >= 1 / 1023
/// (2^-106 > 2^-126): a GPU that flushes subnormals (Vulkan does not require them) then
/// computes what the CPU reference does.
inline constexpr float kBandWeightScale = 0x1p24f;
/// A coarse level's two weights of one sample (its two sets of sums, bandSumSets): band k's,
/// featherWeight^p_k with p_k = 2^squarings, and band k - 1's, with 2 p_k; squarings =
/// bandSquarings(k) < 0. -squarings square roots of w, the finer band's one fewer, each at
/// least kBandWeightFloor, both times kBandWeightScale (shaders/composite.comp's bandWeights,
/// the same float operations).
struct BandWeights {
  float band, finer;
};
inline BandWeights bandWeights(float feather_weight, int squarings) {
  UKFPANO_ENSURE(squarings < 0);
  float v = feather_weight;
  for (int i = 0; i < -squarings - 1; ++i) v = std::sqrt(v);
  return {std::max(std::sqrt(v), kBandWeightFloor) * kBandWeightScale,
          std::max(v, kBandWeightFloor) * kBandWeightScale};
}
/// Coarse levels also take samples up to this far outside a frame (level-0 frame pixels), at
/// the weight floor, so that a coarse pixel whose centre lies just beyond the covered area
/// still holds the colour there and the collapse does not darken the coverage border: twice
/// the pixel of `level` (levelPanorama(pano, k)) in frame pixels at the frame's focal length;
/// 0 at level 0, the feather pass.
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

/// A level pixel's running sums are those of feather: rgb = sum(w c), a = sum(w), w a band
/// weight; its value is rgb / a (0 where a = 0: no sample).
inline glm::vec3 bandMean(const glm::vec4& sums) {
  return sums.w > 0.0f ? glm::vec3(sums) / sums.w : glm::vec3(0.0f);
}

/// Sets of running sums that panorama level k keeps, stacked as rows of one accumulator (level
/// k's W_k x (sets H_k) pixels): rows [0, H_k) weigh each sample with band k's weight (level 0:
/// feather's accumulator); levels k >= 1 also keep, in rows [H_k, 2 H_k), the same samples with
/// band k - 1's weight, from which the collapse takes band k - 1's low-pass.
inline int bandSumSets(int k) { return k == 0 ? 1 : 2; }

/// The collapse (Burt-Adelson eq. 4 on bands formed in panorama space): from the coarsest
/// level down, out_k = mean_k + EXPAND(out_{k+1} - lowpass_{k+1}), mean_k level k's blend with
/// band k's weights (its first set of sums), lowpass_{k+1} level k + 1's blend with band k's
/// weights (its second set), out_{K-1} = mean_{K-1}; EXPAND bilinear, wrapping in x (both
/// projections span 360 deg of longitude) and clamped in y. So band k of the result is
/// mean_k - EXPAND(lowpass_{k+1}), the band-pass of one blend, and a frame alone gives its own
/// render: the sum telescopes to mean_0. The residual out_k - lowpass_k is stored back into
/// level k's first set (times its sum of weights), in place in `levels` (sizes of
/// levelPanorama times bandSumSets); level 0 ends as out_0 (clamped to [0, 1] on output), alpha
/// from its coverage. shaders/collapse.comp's math.
void collapseBands(std::span<std::vector<glm::vec4>> levels, const PanoramaSpec& pano);

/// Bilinear position in the coarse level of a fine-level pixel centre along one axis:
/// (i + 0.5) coarse / fine - 0.5.
inline float expandCoordinate(int i, int fine, int coarse) {
  return (float(i) + 0.5f) * (float(coarse) / float(fine)) - 0.5f;
}

}  // namespace ukfpano::render
