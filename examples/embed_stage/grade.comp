#version 450
// The caller's pass before the panorama stage: a colour grade of the raw frames, written into
// the buffer that the stage then reads as its frame texel buffer.
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Raw { uint raw[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Graded { uint graded[]; };
layout(push_constant) uniform Push { uint texels; } pc;

// Warm grade: rows of the matrix applied to linear RGB in [0, 1]; main.cpp has its CPU twin.
const mat3 kGrade = mat3(1.10, 0.05, 0.00,   // column 0: contribution of red
                         0.05, 0.95, 0.05,   // column 1: green
                         0.00, 0.05, 0.80);  // column 2: blue

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= pc.texels) return;
  const vec4 c = unpackUnorm4x8(raw[i]);
  graded[i] = packUnorm4x8(vec4(clamp(kGrade * c.rgb, 0.0, 1.0), c.a));
}
