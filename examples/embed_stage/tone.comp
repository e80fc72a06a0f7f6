#version 450
// The caller's pass after the panorama stage: a tone curve on the panorama, in place.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rgba8) uniform image2D uPanorama;

void main() {
  const ivec2 p = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(p, imageSize(uPanorama)))) return;
  const vec4 c = imageLoad(uPanorama, p);
  // Smoothstep contrast curve (slope <= 1.5, so one level of input differs by <= 2 after it).
  imageStore(uPanorama, p, vec4(c.rgb * c.rgb * (3.0 - 2.0 * c.rgb), c.a));
}
