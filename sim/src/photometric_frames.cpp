#include <algorithm>
#include <cmath>
#include <random>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"
#include "ukfpano/sim/synth.hpp"

namespace ukfpano::sim {

void applyPhotometric(FrameStack& frames, const render::CameraModel& camera,
                      const render::PhotometricModel& model, unsigned threads) {
  UKFPANO_ENSURE(frames.width == camera.width && frames.height == camera.height);
  UKFPANO_ENSURE(model.gains.size() <= frames.count());
  for (const glm::vec3& g : model.gains)
    UKFPANO_ENSURE(g.r > 0.0f && g.g > 0.0f && g.b > 0.0f && std::isfinite(g.r + g.g + g.b));
  UKFPANO_ENSURE(!render::vignettingProblem(camera, model.vignetting));
  // One factor per pixel position, shared by every frame.
  const float scale = render::vignettingScale(camera);
  std::vector<float> V(std::size_t(camera.width) * std::size_t(camera.height));
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x)
      V[std::size_t(y) * std::size_t(camera.width) + std::size_t(x)] =
          render::vignettingFactor(camera, model.vignetting, scale, glm::vec2(x, y));
  parallelFor(frames.count(), threads, [&](std::size_t k) {
    const glm::vec3 g = model.gain(k);
    std::uint8_t* p = frames.frame(k);
    for (std::size_t i = 0; i < V.size(); ++i, p += 4)
      for (int c = 0; c < 3; ++c)
        p[c] = std::uint8_t(std::lround(std::clamp(float(p[c]) * g[c] * V[i], 0.0f, 255.0f)));
  });
}

std::vector<glm::vec3> logNormalGains(std::size_t count, double sigma, std::uint32_t seed) {
  std::mt19937 rng(seed);
  // Uniform in (0, 1] from the engine's 32 bits (std::uniform_real_distribution and
  // std::normal_distribution differ between standard libraries).
  auto uniform = [&] { return (double(rng()) + 1.0) / 4294967296.0; };
  std::vector<glm::vec3> gains;
  gains.reserve(count);
  for (std::size_t k = 0; k < count; ++k) {
    const double u1 = uniform();
    const double u2 = uniform();
    const double n = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    gains.emplace_back(float(std::exp(sigma * n)));
  }
  return gains;
}

}  // namespace ukfpano::sim
