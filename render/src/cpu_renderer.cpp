#include "ukfpano/render/cpu_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>

#include "ukfpano/core/parallel.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/render/detail/binning.hpp"

namespace ukfpano::render {
namespace {

glm::vec4 texel(const FrameStack& frames, std::size_t k, int x, int y) {
  const std::uint8_t* p = frames.frame(k) + (std::size_t(y) * frames.width + x) * 4;
  return glm::vec4(p[0], p[1], p[2], p[3]) * (1.0f / 255.0f);
}

std::uint8_t toUnorm8(float v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

}  // namespace

glm::vec4 sampleBilinear(const FrameStack& frames, std::size_t k, glm::vec2 uv) {
  const glm::vec2 fl = glm::floor(uv);
  const glm::vec2 t = uv - fl;
  const int x0 = std::clamp(int(fl.x), 0, frames.width - 1);
  const int x1 = std::clamp(int(fl.x) + 1, 0, frames.width - 1);
  const int y0 = std::clamp(int(fl.y), 0, frames.height - 1);
  const int y1 = std::clamp(int(fl.y) + 1, 0, frames.height - 1);
  const glm::vec4 top = glm::mix(texel(frames, k, x0, y0), texel(frames, k, x1, y0), t.x);
  const glm::vec4 bottom = glm::mix(texel(frames, k, x0, y1), texel(frames, k, x1, y1), t.x);
  return glm::mix(top, bottom, t.y);
}

Rgba8Image renderCpu(const CompositeJob& job, const Region& region, unsigned threads,
                     RenderStats* stats) {
  ensureValid(job, region);
  Stopwatch t0;
  const TileBins bins = binFrames(job, region);
  if (stats) {
    stats->bin_s += t0.seconds();
    stats->samples += binnedSamples(bins, region);
    ++stats->batches;
  }
  t0.restart();
  std::vector<glm::mat3> R_cam_world(job.size());
  for (std::size_t k = 0; k < job.size(); ++k) R_cam_world[k] = glm::transpose(job.R_world_cam[k]);
  Rgba8Image out(region.width, region.height);
  parallelFor(bins.tileCount(), threads, [&](std::size_t t) {
    const int tx = int(t % bins.tiles_x), ty = int(t / bins.tiles_x);
    for (int y = ty * kTileHeight; y < std::min((ty + 1) * kTileHeight, region.height); ++y)
      for (int x = tx * kTileWidth; x < std::min((tx + 1) * kTileWidth, region.width); ++x) {
        const glm::vec3 d = panoramaDirection(job.pano, float(region.x + x), float(region.y + y));
        glm::vec4 acc(0.0f);
        for (std::uint32_t e = bins.offsets[t]; e < bins.offsets[t + 1]; ++e) {
          const std::uint32_t entry = bins.entries[e];
          const auto uv = projectToCamera(job.camera, R_cam_world[entry] * d);
          if (!uv || !insideFrame(job.camera, *uv)) continue;
          const glm::vec4 c = sampleBilinear(*job.frames, job.frame_index[entry], *uv);
          if (job.blend == Blend::kLatest) {
            acc = glm::vec4(glm::vec3(c), 1.0f);
          } else {
            const float w = featherWeight(job.camera, *uv);
            acc += glm::vec4(glm::vec3(c) * w, w);
          }
        }
        std::uint8_t* p = out.at(x, y);
        if (acc.w > 0.0f) {
          const glm::vec3 rgb =
              job.blend == Blend::kLatest ? glm::vec3(acc) : glm::vec3(acc) / acc.w;
          p[0] = toUnorm8(rgb.r);
          p[1] = toUnorm8(rgb.g);
          p[2] = toUnorm8(rgb.b);
          p[3] = 255;
        }  // else background: zero colour, alpha 0 (Rgba8Image starts zeroed)
      }
  });
  if (stats) stats->gpu_s += t0.seconds();
  return out;
}

CpuRenderer::CpuRenderer(unsigned threads)
    : threads_(threads ? threads : std::max(1u, std::thread::hardware_concurrency())) {}

Rgba8Image CpuRenderer::render(const CompositeJob& job, const Region& region, RenderStats* stats) {
  return renderCpu(job, region, threads_, stats);
}

std::string CpuRenderer::description() const {
  return "CPU reference (" + std::to_string(threads_) + " threads)";
}

}  // namespace ukfpano::render
