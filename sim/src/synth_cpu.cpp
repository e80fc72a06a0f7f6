#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "synth_frames.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"
#include "ukfpano/render/frame_rotations.hpp"
#include "ukfpano/sim/synth.hpp"

namespace ukfpano::sim {
// The synthesiser is the renderer's inverse: it speaks the renderer's vocabulary throughout.
using namespace render;  // NOLINT(google-build-using-namespace)
namespace {

glm::vec4 worldTexel(const Rgba8Image& w, int x, int y) {
  if (x < 0) x += w.width;
  if (x >= w.width) x -= w.width;
  y = std::clamp(y, 0, w.height - 1);
  const std::uint8_t* p = w.at(x, y);
  return glm::vec4(p[0], p[1], p[2], p[3]) * (1.0f / 255.0f);
}

glm::vec4 sampleWorld(const Rgba8Image& w, glm::vec3 d) {
  const glm::vec2 q = equirectPixel(d, w.width, w.height);
  const glm::vec2 fl = glm::floor(q);
  const glm::vec2 t = q - fl;
  const int x = int(fl.x), y = int(fl.y);
  const glm::vec4 top = glm::mix(worldTexel(w, x, y), worldTexel(w, x + 1, y), t.x);
  const glm::vec4 bottom = glm::mix(worldTexel(w, x, y + 1), worldTexel(w, x + 1, y + 1), t.x);
  return glm::mix(top, bottom, t.y);
}

}  // namespace

std::size_t addFramesAlong(SynthJob& job, const RotationLog& log, double rate_hz, double offset_s,
                           double max_gap_s) {
  UKFPANO_ENSURE(rate_hz > 0 && log.size() > 0);
  const auto count = std::size_t((log.t.back() - log.t.front()) * rate_hz + 1e-9) + 1;
  std::vector<double> times(count);
  for (std::size_t k = 0; k < count; ++k) times[k] = log.t.front() + double(k) / rate_hz;
  const MatchedFrames m = matchFrames(times, log, 0.0, max_gap_s);
  for (std::size_t i = 0; i < m.frame_index.size(); ++i) {
    job.R_world_cam.push_back(m.R_world_cam[i]);
    job.ts.push_back(times[m.frame_index[i]] + offset_s);
  }
  return m.skipped();
}

FrameStack framesFor(const SynthJob& job) {
  UKFPANO_ENSURE(job.world && job.world->width > 0 && job.world->height > 0);
  UKFPANO_ENSURE(job.R_world_cam.size() == job.ts.size() && job.supersample >= 1);
  FrameStack out;
  out.width = job.camera.width;
  out.height = job.camera.height;
  out.ts = job.ts;
  out.rgba.resize(out.count() * out.frameBytes());
  return out;
}

FrameStack synthesizeCpu(const SynthJob& job, unsigned threads) {
  FrameStack out = framesFor(job);
  const CameraModel& cam = job.camera;
  const int s = job.supersample;
  const std::size_t rays_per_pixel = std::size_t(s) * std::size_t(s);
  // A pixel's rays are the same in every frame (and cameraRay is the costly part for lenses
  // that need Newton steps): each row's are computed once, then turned into every frame.
  parallelFor(std::size_t(cam.height), threads, [&](std::size_t r) {
    const int y = int(r);
    std::vector<glm::vec3> rays;
    rays.reserve(std::size_t(cam.width) * rays_per_pixel);
    for (int x = 0; x < cam.width; ++x)
      for (int sy = 0; sy < s; ++sy)
        for (int sx = 0; sx < s; ++sx) {
          const glm::vec2 uv = glm::vec2(x, y) - 0.5f + (glm::vec2(sx, sy) + 0.5f) / float(s);
          rays.push_back(cameraRay(cam, uv.x, uv.y));
        }
    for (std::size_t k = 0; k < out.count(); ++k) {
      const glm::mat3& R = job.R_world_cam[k];
      std::uint8_t* row = out.frame(k) + std::size_t(y) * std::size_t(cam.width) * 4;
      for (int x = 0; x < cam.width; ++x) {
        glm::vec4 sum(0.0f);
        for (std::size_t i = 0; i < rays_per_pixel; ++i)
          sum += sampleWorld(*job.world, R * rays[std::size_t(x) * rays_per_pixel + i]);
        const glm::vec3 c = glm::vec3(sum) / float(s * s);
        std::uint8_t* p = row + std::size_t(x) * 4;
        for (int i = 0; i < 3; ++i)
          p[i] = std::uint8_t(std::lround(std::clamp(c[i], 0.0f, 1.0f) * 255.0f));
        p[3] = 255;
      }
    }
  });
  return out;
}

}  // namespace ukfpano::sim
