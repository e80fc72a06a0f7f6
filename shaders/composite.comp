#version 450
// Inverse-maps every pixel of a panorama region into the camera frames of its tile's list and
// composites them. One workgroup per 32x32 tile (binning.hpp); each invocation keeps
// kPixelsX * kPixelsY pixels (directions and accumulators) in arrays indexed by constants once
// the loops unroll (registers and stack slots, not per-lane memory) and loops over the tile's
// frames once (see shared/notes/lavapipe-performance.md and docs/rendering.md for this shape).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x = 8, local_size_y = 4, local_size_z = 1) in;

layout(constant_id = 0) const uint kProjection = 0u;  // 0 equirect, 1 cylindrical
layout(constant_id = 1) const uint kCamera = 0u;  // 0 pinhole, 1 equiangular, 2 fisheye, 3 radtan
layout(constant_id = 2) const uint kBlend = 1u;       // 0 latest, 1 feather, 2 multiband
layout(constant_id = 3) const uint kPixelsX = 4u;     // tile width = 8 * kPixelsX
layout(constant_id = 4) const uint kPixelsY = 8u;     // tile height = 4 * kPixelsY
// 1: benchmark roofline. The same tiles and lists, but each pixel only adds one value per
// listed frame (one list fetch and an add: the least work that still visits every pixel once
// per frame footprint) and is written once.
layout(constant_id = 5) const uint kRoofline = 0u;
// 1: exposure compensation. Each sample is multiplied by its entry's 1 / gain (the w of the
// three rotation texels: red, green, blue) over the vignetting V(r) of pc.vignetting.
layout(constant_id = 6) const uint kPhotometric = 0u;
// kBlend 2: log2 of the band weight's exponent p_k of this pass's level (render::bandSquarings;
// negative: square roots). A constant, so that bandWeights is straight-line code: read from a
// push constant, the multiband passes took about 8 % longer on llvmpipe (docs/rendering.md).
layout(constant_id = 7) const int kBandSquarings = 0;

#include "geometry.glsl"

// RGBA8 frames, one after another; kBlend 2: the batch's frame pyramids (levels 1.. of
// render::BandLayout, Gaussian levels as A2B10G10R10_UNORM_PACK32 of value / scale)
layout(set = 0, binding = 0) uniform samplerBuffer uFrames;
// R_cam_world rows, 3 per entry; w: 1 / gain (kPhotometric); kBlend 2: the first's is the
// frame's pyramid scale
layout(set = 0, binding = 1) uniform samplerBuffer uRotations;
layout(set = 0, binding = 2) uniform usamplerBuffer uTiles;  // offsets[tiles + 1], entries
// batches: sum rgb*w, sum w (kBlend 2: twice the level's height, rows [H, 2H) the same samples
// with the next finer band's weights)
layout(set = 0, binding = 3, rgba32f) uniform image2D uAccum;
layout(set = 0, binding = 4, rgba8) uniform writeonly image2D uOut;

layout(push_constant) uniform Push {
  vec4 camera;         // fx, fy, cx, cy
  vec4 lensK;          // fisheye k1..k4; radtan k1, k2, p1, p2
  vec2 lensL;          // radtan k3; the lens limit (CameraModel::limit)
  vec2 panoSize;       // full panorama W, H
  vec2 frameSize;      // camera frame w, h
  ivec2 regionOrigin;  // region top-left in the full panorama
  ivec2 regionSize;
  float tanLatMax;     // cylindrical only
  uint flags;          // kLoadAccumulator | kStoreAccumulator | ... below
  uint tilesX;
  uint entryBase;      // first entry index of this batch (entries are global)
  uint tileRowBase;    // first tile row of this dispatch (long renders go in chunks)
  uint tileColBase;    // first tile column (streaming updates dispatch a frame's footprint)
  vec4 vignetting;     // a, b, c of 1 + a r^2 + b r^4 + c r^6; 1 / half-diagonal^2 (px^-2)
  uint bandBase;       // multiband: first texel of the level (frame slot 0)
  uint bandSize;       // multiband: level frame width | height << 16
  float bandMargin;    // multiband: samples this far outside the frame (frame pixels)
}
pc;

// Pass flags: StageFlags in composite_stage.hpp, same names and values.
const uint kLoadAccumulator = 1u;   // start from the accumulator (a later batch)
const uint kStoreAccumulator = 2u;  // keep running sums for a later batch
const uint kStoreOutput = 4u;       // write the normalised RGBA8 result
const uint kSkipEmptyTiles = 8u;    // leave tiles with no frame untouched (streaming updates)

const uint kPixels = kPixelsX * kPixelsY;

// Manual bilinear (not the sampler's): matches the CPU reference to rounding.
vec4 sampleBilinear(vec2 uv, int layer) {
  vec2 fl = floor(uv);
  vec2 t = uv - fl;
  ivec2 size = ivec2(pc.frameSize);
  ivec2 i0 = clamp(ivec2(fl), ivec2(0), size - 1);
  ivec2 i1 = clamp(ivec2(fl) + 1, ivec2(0), size - 1);
  int base = layer * size.x * size.y;
  int row0 = base + i0.y * size.x, row1 = base + i1.y * size.x;
  vec4 a = texelFetch(uFrames, row0 + i0.x);
  vec4 b = texelFetch(uFrames, row0 + i1.x);
  vec4 c = texelFetch(uFrames, row1 + i0.x);
  vec4 d = texelFetch(uFrames, row1 + i1.x);
  return mix(mix(a, b, t.x), mix(c, d, t.x), t.y);
}

// Bilinear sample of level pixel uv of the pyramid in slot `layer` (edges clamped), in units
// of the frame's scale: render::sampleBand in cpu_renderer.cpp.
vec3 sampleBand(vec2 uv, int layer) {
  vec2 fl = floor(uv);
  vec2 t = uv - fl;
  ivec2 size = ivec2(int(pc.bandSize & 0xffffu), int(pc.bandSize >> 16));
  ivec2 i0 = clamp(ivec2(fl), ivec2(0), size - 1);
  ivec2 i1 = clamp(ivec2(fl) + 1, ivec2(0), size - 1);
  int base = int(pc.bandBase) + layer * size.x * size.y;
  int row0 = base + i0.y * size.x, row1 = base + i1.y * size.x;
  vec3 a = texelFetch(uFrames, row0 + i0.x).rgb;
  vec3 b = texelFetch(uFrames, row0 + i1.x).rgb;
  vec3 c = texelFetch(uFrames, row1 + i0.x).rgb;
  vec3 d = texelFetch(uFrames, row1 + i1.x).rgb;
  return mix(mix(a, b, t.x), mix(c, d, t.x), t.y);
}

// Band k's weight (x) and band k - 1's (y) of a sample: -kBandSquarings square roots of the
// feather weight, the finer band's one fewer, each at least 2^-120, times 2^24
// (render::kBandWeightFloor, kBandWeightScale): render::bandWeights.
vec2 bandWeights(float w) {
  float v = w;
  for (int i = 0; i < -kBandSquarings - 1; ++i) v = sqrt(v);
  return max(vec2(sqrt(v), v), vec2(ldexp(1.0, -120))) * ldexp(1.0, 24);
}

void main() {
  const uvec2 tileId = gl_WorkGroupID.xy + uvec2(pc.tileColBase, pc.tileRowBase);
  const ivec2 tileOrigin = ivec2(tileId) * ivec2(8 * kPixelsX, 4 * kPixelsY);
  const ivec2 lane = ivec2(gl_LocalInvocationID.xy);
  const uint tile = tileId.y * pc.tilesX + tileId.x;
  const uint begin = texelFetch(uTiles, int(tile)).x;
  const uint end = texelFetch(uTiles, int(tile) + 1).x;
  if ((pc.flags & kSkipEmptyTiles) != 0u && begin == end) return;  // uniform per workgroup
  if (kRoofline != 0u) {
    for (uint i = 0u; i < kPixels; ++i) {
      ivec2 p = tileOrigin + lane + ivec2(8 * int(i % kPixelsX), 4 * int(i / kPixelsX));
      float a = 0.0;
      for (uint e = begin; e < end; ++e) a += float(texelFetch(uTiles, int(e)).x & 1u);
      if (all(lessThan(p, pc.regionSize))) imageStore(uOut, p, vec4(a * (1.0 / 1024.0)));
    }
    return;
  }
  vec3 dir[kPixels];
  vec4 acc[kPixels];
  for (uint i = 0u; i < kPixels; ++i) {
    ivec2 p = tileOrigin + lane + ivec2(8 * int(i % kPixelsX), 4 * int(i / kPixelsX));
    dir[i] = panoramaDirection(vec2(p + pc.regionOrigin), pc.panoSize, pc.tanLatMax);
    bool inside = all(lessThan(p, pc.regionSize));
    acc[i] = ((pc.flags & kLoadAccumulator) != 0u && inside) ? imageLoad(uAccum, p) : vec4(0.0);
  }
  if (kBlend == 2u) {
    // The second set of sums, rows [H, 2H) of the accumulator: band k - 1's weights.
    const ivec2 finerRows = ivec2(0, pc.regionSize.y);
    vec4 accFiner[kPixels];
    for (uint i = 0u; i < kPixels; ++i) {
      ivec2 p = tileOrigin + lane + ivec2(8 * int(i % kPixelsX), 4 * int(i / kPixelsX));
      bool inside = all(lessThan(p, pc.regionSize));
      accFiner[i] =
          ((pc.flags & kLoadAccumulator) != 0u && inside) ? imageLoad(uAccum, p + finerRows) : vec4(0.0);
    }
    const vec2 levelScale = vec2(float(pc.bandSize & 0xffffu), float(pc.bandSize >> 16)) / pc.frameSize;
    const vec2 lo = vec2(-0.5 - pc.bandMargin), hi = pc.frameSize - 0.5 + pc.bandMargin;
    for (uint e = begin; e < end; ++e) {
      const int local = int(texelFetch(uTiles, int(e)).x - pc.entryBase);
      const vec4 t0 = texelFetch(uRotations, 3 * local);
      const vec3 r0 = t0.xyz;
      const float scale = t0.w;
      const vec3 r1 = texelFetch(uRotations, 3 * local + 1).xyz;
      const vec3 r2 = texelFetch(uRotations, 3 * local + 2).xyz;
      // Rows in three passes, as in the feather loop below.
      [[unroll]] for (uint y = 0u; y < kPixelsY; ++y) {
        vec2 uv[kPixelsX];
        bool seen[kPixelsX];
        vec3 c[kPixelsX];
        [[unroll]] for (uint x = 0u; x < kPixelsX; ++x) {
          const uint i = y * kPixelsX + x;
          vec3 d = vec3(dot(r0, dir[i]), dot(r1, dir[i]), dot(r2, dir[i]));
          seen[x] = projectToCamera(d, pc.camera, pc.lensK, pc.lensL, uv[x]) &&
                    uv[x].x >= lo.x && uv[x].x <= hi.x && uv[x].y >= lo.y && uv[x].y <= hi.y;
        }
        [[unroll]] for (uint x = 0u; x < kPixelsX; ++x) {
          c[x] = vec3(0.0);
          if (seen[x]) c[x] = sampleBand((uv[x] + 0.5) * levelScale - 0.5, local);
        }
        [[unroll]] for (uint x = 0u; x < kPixelsX; ++x) {
          const uint i = y * kPixelsX + x;
          if (!seen[x]) continue;
          vec2 wk = bandWeights(featherWeight(uv[x], pc.frameSize));
          acc[i] += vec4(c[x] * scale * wk.x, wk.x);
          accFiner[i] += vec4(c[x] * scale * wk.y, wk.y);
        }
      }
    }
    for (uint i = 0u; i < kPixels; ++i) {
      ivec2 p = tileOrigin + lane + ivec2(8 * int(i % kPixelsX), 4 * int(i / kPixelsX));
      if (!all(lessThan(p, pc.regionSize))) continue;
      imageStore(uAccum, p, acc[i]);
      imageStore(uAccum, p + finerRows, accFiner[i]);
    }
    return;
  }
  for (uint e = begin; e < end; ++e) {
    const int local = int(texelFetch(uTiles, int(e)).x - pc.entryBase);
    const vec4 t0 = texelFetch(uRotations, 3 * local);
    const vec4 t1 = texelFetch(uRotations, 3 * local + 1);
    const vec4 t2 = texelFetch(uRotations, 3 * local + 2);
    const vec3 r0 = t0.xyz, r1 = t1.xyz, r2 = t2.xyz;
    const vec3 invGain = vec3(t0.w, t1.w, t2.w);
    // A row of the invocation's pixels at a time, in three passes: project, fetch, blend. With
    // a row's texel fetches issued together, before any arithmetic on them, the CPU overlaps
    // their latencies on llvmpipe (docs/rendering.md, "Fetches first"). [[unroll]]: the
    // arrays must be indexed by constants.
    [[unroll]] for (uint y = 0u; y < kPixelsY; ++y) {
      vec2 uv[kPixelsX];
      bool seen[kPixelsX];
      vec4 c[kPixelsX];
      [[unroll]] for (uint x = 0u; x < kPixelsX; ++x) {
        const uint i = y * kPixelsX + x;
        vec3 d = vec3(dot(r0, dir[i]), dot(r1, dir[i]), dot(r2, dir[i]));
        seen[x] = projectToCamera(d, pc.camera, pc.lensK, pc.lensL, uv[x]) &&
                  insideFrame(uv[x], pc.frameSize);
      }
      [[unroll]] for (uint x = 0u; x < kPixelsX; ++x) {
        c[x] = vec4(0.0);
        if (seen[x]) c[x] = sampleBilinear(uv[x], local);
      }
      [[unroll]] for (uint x = 0u; x < kPixelsX; ++x) {
        const uint i = y * kPixelsX + x;
        if (!seen[x]) continue;
        bool clipped = false;
        if (kPhotometric != 0u) {
          float v = vignettingFactor(uv[x], pc.camera, pc.vignetting);
          vec3 k = invGain / v;
          clipped = clippedSample(c[x].rgb, k);
          c[x].rgb = c[x].rgb * k;
        }
        if (kBlend == 0u) {
          acc[i] = vec4(c[x].rgb, 1.0);
        } else {
          float w = featherWeight(uv[x], pc.frameSize);
          if (clipped) w *= kClippedWeight;
          acc[i] += vec4(c[x].rgb * w, w);
        }
      }
    }
  }
  for (uint i = 0u; i < kPixels; ++i) {
    ivec2 p = tileOrigin + lane + ivec2(8 * int(i % kPixelsX), 4 * int(i / kPixelsX));
    if (any(greaterThanEqual(p, pc.regionSize))) continue;
    if ((pc.flags & kStoreAccumulator) != 0u) imageStore(uAccum, p, acc[i]);
    if ((pc.flags & kStoreOutput) != 0u) {
      vec4 result = vec4(0.0);  // uncovered: background black, alpha 0
      if (acc[i].w > 0.0) result = vec4(kBlend == 0u ? acc[i].rgb : acc[i].rgb / acc[i].w, 1.0);
      imageStore(uOut, p, result);
    }
  }
}
