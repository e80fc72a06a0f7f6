#pragma once
/// The photometric model of a recording (docs/rendering.md#exposure-and-vignetting): frame k's
/// pixel at (u, v) records `gain_k V(r) L`, L the scene's radiance in the frame's 8-bit units,
/// gain_k per channel (white balance) or the same for all three, and one radial vignetting
/// polynomial V shared by the frames (Hugin's `1 + a r^2 + b r^4 + c r^6`). The renderer divides
/// each sample by `gain_k V(r)` (shaders/composite.comp and the CPU reference alike);
/// sim::applyPhotometric multiplies by it. r is the distance from the principal point (cx, cy)
/// in pixels over the frame's half-diagonal `0.5 sqrt(w^2 + h^2)`: r = 1 at the corners of a
/// frame whose principal point is its centre (docs/conventions.md#vignetting).
#include <glm/glm.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ukfpano/render/geometry.hpp"

namespace ukfpano::render {

/// V(r) = 1 + a r^2 + b r^4 + c r^6; all zero is no fall-off.
struct Vignetting {
  float a = 0.0f, b = 0.0f, c = 0.0f;
  bool isIdentity() const { return a == 0.0f && b == 0.0f && c == 0.0f; }
  bool operator==(const Vignetting&) const = default;
};

/// 1 / (half-diagonal)^2 of the frame, pixels^-2: r^2 = |uv - (cx, cy)|^2 times this. Float,
/// computed as the composite stage's push constant is (the same bits on both sides).
inline float vignettingScale(const CameraModel& cam) {
  const float w = float(cam.width), h = float(cam.height);
  return 4.0f / (w * w + h * h);
}

/// V at frame pixel uv: the same float operations as vignettingFactor in shaders/geometry.glsl.
inline float vignettingFactor(const CameraModel& cam, const Vignetting& v, float scale,
                              glm::vec2 uv) {
  const float du = uv.x - cam.cx, dv = uv.y - cam.cy;
  const float r2 = (du * du + dv * dv) * scale;
  return 1.0f + r2 * (v.a + r2 * (v.b + r2 * v.c));
}

/// Sample levels (0..1) from which a channel counts as clipped: the sensor's top records only
/// a lower bound of the scene.
inline constexpr float kClipLevel = 250.0f / 255.0f;
/// The feather weight factor of a clipped sample that compensation would darken (below).
inline constexpr float kClippedWeight = 1.0f / 1024.0f;
/// True when a channel of sample c (0..1) is clipped and its compensation factor k =
/// 1 / (gain V) is below 1: compensated, it would be darker than the scene was. Such samples
/// get kClippedWeight of their feather weight, so they fill only pixels no other frame sees
/// (shaders/geometry.glsl's clippedSample). k >= 1 (an identity model) never triggers it.
inline bool clippedSample(glm::vec3 c, glm::vec3 k) {
  return (c.x >= kClipLevel && k.x < 1.0f) || (c.y >= kClipLevel && k.y < 1.0f) ||
         (c.z >= kClipLevel && k.z < 1.0f);
}

/// The largest r (half-diagonals) of a point of the frame [-0.5, w - 0.5] x [-0.5, h - 0.5]:
/// its corner farthest from the principal point.
double maxVignettingRadius(const CameraModel& cam);

/// Why `v` cannot describe a camera with frames like `cam`, or nullopt: a non-finite
/// coefficient, or V(r) <= kMinVignetting somewhere in r in [0, maxVignettingRadius(cam)]
/// (a polynomial that reaches zero or goes negative inside the frame). One line, no period.
std::optional<std::string> vignettingProblem(const CameraModel& cam, const Vignetting& v);
/// The smallest V that vignettingProblem() accepts inside the frame: below it a frame records
/// (nearly) nothing there and compensation would divide by (nearly) zero.
constexpr double kMinVignetting = 0.05;

/// A recording's model: one gain per frame of the recording (its read order, RGB) and the
/// shared vignetting. No gains: every gain 1.
struct PhotometricModel {
  std::vector<glm::vec3> gains;
  Vignetting vignetting;
  /// Every gain exactly 1 and no fall-off: rendering with it is rendering without it.
  bool isIdentity() const;
  /// Gain of frame k (1 beyond the gains held).
  glm::vec3 gain(std::size_t k) const { return k < gains.size() ? gains[k] : glm::vec3(1.0f); }
};

}  // namespace ukfpano::render
