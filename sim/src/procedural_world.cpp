#include "ukfpano/sim/procedural_world.hpp"

#include <algorithm>
#include <cmath>
#include <glm/glm.hpp>

#include "ukfpano/core/ensure.hpp"

namespace ukfpano::sim {
namespace {

constexpr float kPi = 3.14159265358979f;

/// Smooth value in [-1, 1]: a few incommensurate waves, periodic in azimuth a.
float waves(float a, float e, float scale, float phase) {
  return (std::sin(scale * a + phase) * std::cos(scale * 1.7f * e - phase) +
          0.5f * std::sin(scale * 2.3f * a - 1.3f * phase + 3.0f * e) +
          0.25f * std::sin(std::round(scale * 4.1f) * a + scale * 5.3f * e + phase)) /
         1.75f;
}

glm::vec3 colourAt(float a, float e) {
  const float horizon =
      0.10f + 0.06f * std::sin(3 * a) + 0.04f * std::sin(7 * a + 1) + 0.02f * std::sin(19 * a + 2);
  if (e > horizon) {
    const float t = std::clamp((e - horizon) / (kPi / 2 - horizon), 0.0f, 1.0f);
    glm::vec3 sky = glm::mix(glm::vec3(0.75f, 0.85f, 0.95f), glm::vec3(0.15f, 0.35f, 0.75f), t);
    const float cloud = std::clamp(waves(a, e, 6.0f, 0.7f) * 1.5f - 0.2f, 0.0f, 1.0f);
    sky = glm::mix(sky, glm::vec3(0.97f), cloud * (1.0f - t * 0.5f));
    const glm::vec2 sun(a - 0.8f, e - 0.5f);
    if (glm::length(sun) < 0.06f) sky = glm::vec3(1.0f, 0.95f, 0.7f);
    return sky;
  }
  if (e > 0.0f) {  // mountains: rock with snow near the ridge
    const float ridge = (horizon - e) / horizon;
    const glm::vec3 rock =
        glm::vec3(0.42f, 0.38f, 0.36f) * (0.8f + 0.2f * waves(a, e, 40.0f, 2.0f));
    return ridge < 0.2f ? glm::vec3(0.92f) : rock;
  }
  // Ground: checker on a latitude-longitude grid with colour variation, and landmarks.
  const int cell = (int(std::floor(a * 12.0f / kPi)) + int(std::floor(e * 24.0f / kPi))) & 1;
  glm::vec3 ground = cell ? glm::vec3(0.25f, 0.45f, 0.18f) : glm::vec3(0.38f, 0.55f, 0.22f);
  ground *= 0.85f + 0.15f * waves(a, e, 25.0f, 4.0f);
  for (int k = 0; k < 6; ++k) {
    const float centre = -kPi + (k + 0.5f) * kPi / 3.0f;
    if (std::abs(a - centre) < 0.05f && e > -0.5f)
      ground = glm::vec3(k % 3 == 0, k % 3 == 1, k % 3 == 2) * 0.8f + 0.1f;
  }
  return ground;
}

}  // namespace

Rgba8Image proceduralWorld(int width) {
  UKFPANO_ENSURE(width >= 2 && width % 2 == 0);
  Rgba8Image img(width, width / 2);
  for (int row = 0; row < img.height; ++row) {
    const float e = (0.5f - (row + 0.5f) / img.height) * kPi;
    for (int col = 0; col < img.width; ++col) {
      const float a = (0.5f - (col + 0.5f) / img.width) * 2 * kPi;
      const glm::vec3 c = glm::clamp(colourAt(a, e), 0.0f, 1.0f);
      std::uint8_t* p = img.at(col, row);
      for (int i = 0; i < 3; ++i) p[i] = std::uint8_t(std::lround(c[i] * 255.0f));
      p[3] = 255;
    }
  }
  return img;
}

}  // namespace ukfpano::sim
