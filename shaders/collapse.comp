#version 450
// Multi-band collapse (Burt-Adelson eq. 4 on bands formed in panorama space), one level per
// dispatch from the coarsest down: out_k = mean_k + EXPAND(residual_{k+1}), the bilinear EXPAND
// wrapping in x (both projections span 360 deg of longitude) and clamped in y; levels k >= 1
// store residual_k = out_k - lowpass_k back (lowpass_k: rows [H, 2H), the level's sums with band
// k - 1's weights), level 0 writes the RGBA8 output (alpha from its coverage).
// render::collapseBands is the CPU twin.
layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, rgba32f) uniform readonly image2D uCoarse;  // level k + 1, residual
layout(set = 0, binding = 1, rgba32f) uniform image2D uFine;  // level k: sum w c, sum w (2 sets)
layout(set = 0, binding = 2, rgba8) uniform writeonly image2D uOut;

layout(push_constant) uniform Push {
  ivec2 fineSize;    // the level's panorama size (its accumulator: twice as tall for k >= 1)
  ivec2 coarseSize;
  uint flags;
}
pc;

const uint kHasCoarse = 1u;    // add the expanded coarse level (every level but the coarsest)
const uint kWriteOutput = 2u;  // level 0: write the clamped result to uOut, not back to uFine

// A level pixel's value from its sums (rgb = sum w c, a = sum w): render::bandMean.
vec3 bandMean(vec4 s) { return s.w > 0.0 ? s.rgb / s.w : vec3(0.0); }

void main() {
  const ivec2 p = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(p, pc.fineSize))) return;
  const vec4 f = imageLoad(uFine, p);
  vec3 rgb = bandMean(f);
  if ((pc.flags & kHasCoarse) != 0u) {
    const vec2 pos = (vec2(p) + 0.5) * (vec2(pc.coarseSize) / vec2(pc.fineSize)) - 0.5;
    const vec2 fl = floor(pos);
    const vec2 t = pos - fl;
    int x0 = int(fl.x), x1 = int(fl.x) + 1;
    if (x0 < 0) x0 += pc.coarseSize.x;
    if (x1 >= pc.coarseSize.x) x1 -= pc.coarseSize.x;
    const int y0 = clamp(int(fl.y), 0, pc.coarseSize.y - 1);
    const int y1 = clamp(int(fl.y) + 1, 0, pc.coarseSize.y - 1);
    const vec3 top =
        mix(bandMean(imageLoad(uCoarse, ivec2(x0, y0))), bandMean(imageLoad(uCoarse, ivec2(x1, y0))), t.x);
    const vec3 bottom =
        mix(bandMean(imageLoad(uCoarse, ivec2(x0, y1))), bandMean(imageLoad(uCoarse, ivec2(x1, y1))), t.x);
    rgb = rgb + mix(top, bottom, t.y);
  }
  if ((pc.flags & kWriteOutput) == 0u) {
    rgb -= bandMean(imageLoad(uFine, p + ivec2(0, pc.fineSize.y)));
    imageStore(uFine, p, vec4(rgb * f.w, f.w));
    return;
  }
  // Uncovered: background black, alpha 0.
  imageStore(uOut, p, f.w > 0.0 ? vec4(clamp(rgb, 0.0, 1.0), 1.0) : vec4(0.0));
}
