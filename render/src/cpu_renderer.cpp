#include "ukfpano/render/cpu_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <thread>

#include "ukfpano/core/parallel.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/render/detail/binning.hpp"
#include "ukfpano/render/multiband.hpp"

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

namespace {

/// What the shader reads per entry from the w of its rotation rows: 1 / gain (compensating),
/// computed as packRotations computes it.
std::vector<glm::vec3> inverseGains(const CompositeJob& job) {
  std::vector<glm::vec3> inv(job.size(), glm::vec3(1.0f));
  for (std::size_t k = 0; k < job.gain.size(); ++k) inv[k] = 1.0f / job.gain[k];
  return inv;
}

/// Adds the frames listed for tile t to the running sums of each of its pixels: `sums(x, y)`
/// gives the sum of region pixel (x, y). One order of float operations for the whole render
/// and the accumulator, so both give the same bits.
template <typename Sums>
void accumulateTile(const CompositeJob& job, const Region& region, const TileBins& bins,
                    const std::vector<glm::mat3>& R_cam_world,
                    const std::vector<glm::vec3>& inv_gain, std::size_t t, Sums&& sums) {
  const float vignetting_scale = vignettingScale(job.camera);
  const int tx = int(t % bins.tiles_x), ty = int(t / bins.tiles_x);
  for (int y = ty * kTileHeight; y < std::min((ty + 1) * kTileHeight, region.height); ++y)
    for (int x = tx * kTileWidth; x < std::min((tx + 1) * kTileWidth, region.width); ++x) {
      const glm::vec3 d = panoramaDirection(job.pano, float(region.x + x), float(region.y + y));
      glm::vec4& acc = sums(x, y);
      for (std::uint32_t e = bins.offsets[t]; e < bins.offsets[t + 1]; ++e) {
        const std::uint32_t entry = bins.entries[e];
        const auto uv = projectToCamera(job.camera, R_cam_world[entry] * d);
        if (!uv || !insideFrame(job.camera, *uv)) continue;
        glm::vec4 c = sampleBilinear(*job.frames, job.frame_index[entry], *uv);
        bool clipped = false;
        if (job.compensate) {
          // The shader's operations: k = g / V, then c.rgb * k.
          const float V = vignettingFactor(job.camera, job.vignetting, vignetting_scale, *uv);
          const glm::vec3 k = inv_gain[entry] / V;
          clipped = clippedSample(glm::vec3(c), k);
          c = glm::vec4(glm::vec3(c) * k, c.a);
        }
        if (job.blend == Blend::kLatest) {
          acc = glm::vec4(glm::vec3(c), 1.0f);
        } else {
          float w = featherWeight(job.camera, *uv);
          if (clipped) w *= kClippedWeight;
          acc += glm::vec4(glm::vec3(c) * w, w);
        }
      }
    }
}

/// The output pixel of a sum; background (no frame) stays zero colour, alpha 0.
void storePixel(const glm::vec4& acc, Blend blend, std::uint8_t* p) {
  if (acc.w <= 0.0f) return;  // Rgba8Image starts zeroed
  const glm::vec3 rgb = blend == Blend::kLatest ? glm::vec3(acc) : glm::vec3(acc) / acc.w;
  p[0] = toUnorm8(rgb.r);
  p[1] = toUnorm8(rgb.g);
  p[2] = toUnorm8(rgb.b);
  p[3] = 255;
}

std::vector<glm::mat3> camFromWorld(const CompositeJob& job) {
  std::vector<glm::mat3> R_cam_world(job.size());
  for (std::size_t k = 0; k < job.size(); ++k) R_cam_world[k] = glm::transpose(job.R_world_cam[k]);
  return R_cam_world;
}

TileBins binWithStats(const CompositeJob& job, const Region& region, RenderStats* stats) {
  const Stopwatch t0;
  TileBins bins = binFrames(job, region);
  if (stats) {
    stats->bin_s += t0.seconds();
    stats->samples += binnedSamples(bins, region);
    ++stats->batches;
  }
  return bins;
}

/// Adds the frames of `batch` to the feather (or latest) sums of `region`, one per region pixel,
/// row-major: binning, then every tile in parallel. R_cam_world and inv_gain: camFromWorld and
/// inverseGains of the batch.
void accumulateRegion(const CompositeJob& batch, const Region& region,
                      const std::vector<glm::mat3>& R_cam_world,
                      const std::vector<glm::vec3>& inv_gain, unsigned threads, RenderStats* stats,
                      std::vector<glm::vec4>& sums) {
  const TileBins bins = binWithStats(batch, region, stats);
  const Stopwatch t0;
  parallelFor(bins.tileCount(), threads, [&](std::size_t t) {
    accumulateTile(batch, region, bins, R_cam_world, inv_gain, t, [&](int x, int y) -> glm::vec4& {
      return sums[std::size_t(y) * std::size_t(region.width) + std::size_t(x)];
    });
  });
  if (stats) stats->gpu_s += t0.seconds();
}

class CpuAccumulator final : public FrameAccumulator {
 public:
  CpuAccumulator(const CompositeJob& shape, const Region& region, unsigned threads,
                 RenderStats* stats)
      : shape_(shape),
        region_(region),
        threads_(threads),
        stats_(stats),
        sums_(std::size_t(region.width) * std::size_t(region.height), glm::vec4(0.0f)) {
    ensureValidGeometry(shape.pano, shape.camera, region);
  }

  void add(const CompositeJob& batch) override {
    ensureValid(batch, region_);
    accumulateRegion(batch, region_, camFromWorld(batch), inverseGains(batch), threads_, stats_,
                     sums_);
  }

  Rgba8Image finish() override {
    Rgba8Image out(region_.width, region_.height);
    for (int y = 0; y < region_.height; ++y)
      for (int x = 0; x < region_.width; ++x)
        storePixel(sums_[std::size_t(y) * std::size_t(region_.width) + std::size_t(x)],
                   shape_.blend, out.at(x, y));
    return out;
  }

 private:
  CompositeJob shape_;
  Region region_;
  unsigned threads_;
  RenderStats* stats_;
  std::vector<glm::vec4> sums_;
};

/// Bilinear sample of level k >= 1 of the pyramid in batch slot `slot` at level pixel uv (edges
/// clamped), in units of the frame's scale: shaders/composite.comp's sampleBand.
glm::vec3 sampleBand(const BandTexel* buffer, const BandLayout& layout, int k, std::size_t slot,
                     glm::vec2 uv) {
  const glm::ivec2 size = layout.size[std::size_t(k)];
  const glm::vec2 fl = glm::floor(uv);
  const glm::vec2 t = uv - fl;
  const int x0 = std::clamp(int(fl.x), 0, size.x - 1),
            x1 = std::clamp(int(fl.x) + 1, 0, size.x - 1);
  const int y0 = std::clamp(int(fl.y), 0, size.y - 1),
            y1 = std::clamp(int(fl.y) + 1, 0, size.y - 1);
  const BandTexel* base = buffer + layout.texel(k, slot);
  auto at = [&](int x, int y) {
    return decodeBandTexel(base[std::size_t(y) * std::size_t(size.x) + std::size_t(x)]);
  };
  return glm::mix(glm::mix(at(x0, y0), at(x1, y0), t.x), glm::mix(at(x0, y1), at(x1, y1), t.x),
                  t.y);
}

/// Multi-band blending (render/multiband.hpp): a running weighted mean per pixel of every
/// panorama level, the batch's frame pyramids built as the batch arrives, the collapse at
/// finish(). The whole panorama only (one region).
class CpuMultibandAccumulator final : public FrameAccumulator {
 public:
  CpuMultibandAccumulator(const CompositeJob& shape, const Region& region, unsigned threads,
                          RenderStats* stats)
      : shape_(shape), threads_(threads), stats_(stats) {
    ensureValidGeometry(shape.pano, shape.camera, region);
    // Contract: the collapse needs whole levels (the commands refuse multiband in bands).
    UKFPANO_ENSURE(region.x == 0 && region.y == 0 && region.width == shape.pano.width &&
                   region.height == shape.pano.height);
    const int levels = bandCount(shape.camera.width, shape.camera.height);
    for (int k = 0; k < levels; ++k) {
      const PanoramaSpec p = levelPanorama(shape.pano, k);
      levels_.emplace_back(
          std::size_t(bandSumSets(k)) * std::size_t(p.width) * std::size_t(p.height),
          glm::vec4(0.0f));
    }
  }

  void add(const CompositeJob& batch) override {
    ensureValid(batch, batch.fullRegion());
    if (batch.size() == 0) return;
    Stopwatch t0;
    const BandLayout layout = bandLayout(batch.camera, batch.size());
    // Levels 1.. only: level 0 is sampled from the frames themselves, so its part of the
    // buffer is neither copied into nor zeroed.
    const auto buffer = std::make_unique_for_overwrite<BandTexel[]>(layout.totalTexels());
    const std::vector<glm::vec3> inv_gain = inverseGains(batch);
    std::vector<float> scale(batch.size());
    parallelFor(batch.size(), threads_, [&](std::size_t i) {
      const BandCompensation comp{batch.compensate, inv_gain[i], batch.vignetting};
      scale[i] = buildBandLevels(batch.frames->frame(batch.frame_index[i]), batch.camera, comp,
                                 layout, i, buffer.get());
    });
    if (stats_) stats_->upload_s += t0.seconds();
    const std::vector<glm::mat3> R_cam_world = camFromWorld(batch);
    // Level 0: the feather composite of the frames themselves.
    accumulateRegion(batch, batch.fullRegion(), R_cam_world, inv_gain, threads_, stats_,
                     levels_[0]);
    for (int k = 1; k < layout.levels; ++k) {
      CompositeJob level = batch;
      level.pano = levelPanorama(batch.pano, k);
      const float margin = bandMargin(level.pano, batch.camera, k);
      level.camera = marginCamera(batch.camera, margin);
      const Region region = level.fullRegion();
      const TileBins bins = binWithStats(level, region, stats_);
      t0.restart();
      const int squarings = bandSquarings(k);
      std::vector<glm::vec4>& sums = levels_[std::size_t(k)];
      const std::size_t pixels = std::size_t(region.width) * std::size_t(region.height);
      parallelFor(bins.tileCount(), threads_, [&](std::size_t t) {
        const int tx = int(t % bins.tiles_x), ty = int(t / bins.tiles_x);
        for (int y = ty * kTileHeight; y < std::min((ty + 1) * kTileHeight, region.height); ++y)
          for (int x = tx * kTileWidth; x < std::min((tx + 1) * kTileWidth, region.width); ++x) {
            const glm::vec3 d = panoramaDirection(level.pano, float(x), float(y));
            const std::size_t i = std::size_t(y) * std::size_t(region.width) + std::size_t(x);
            glm::vec4 acc = sums[i], acc_finer = sums[pixels + i];
            for (std::uint32_t e = bins.offsets[t]; e < bins.offsets[t + 1]; ++e) {
              const std::uint32_t entry = bins.entries[e];
              const auto uv = projectToCamera(batch.camera, R_cam_world[entry] * d);
              if (!uv || !insideFrameMargin(batch.camera, *uv, margin)) continue;
              const float w = featherWeight(batch.camera, *uv);
              const glm::vec2 uvk = levelCoordinate(*uv, {batch.camera.width, batch.camera.height},
                                                    layout.size[std::size_t(k)]);
              const glm::vec3 c = sampleBand(buffer.get(), layout, k, entry, uvk) * scale[entry];
              const BandWeights wk = bandWeights(w, squarings);
              acc += glm::vec4(c * wk.band, wk.band);
              acc_finer += glm::vec4(c * wk.finer, wk.finer);
            }
            sums[i] = acc;
            sums[pixels + i] = acc_finer;
          }
      });
      if (stats_) stats_->gpu_s += t0.seconds();
    }
  }

  Rgba8Image finish() override {
    collapseBands(levels_, shape_.pano);
    Rgba8Image out(shape_.pano.width, shape_.pano.height);
    const std::vector<glm::vec4>& level0 = levels_[0];
    for (int y = 0; y < out.height; ++y)
      for (int x = 0; x < out.width; ++x) {
        const glm::vec4& acc = level0[std::size_t(y) * std::size_t(out.width) + std::size_t(x)];
        if (!(acc.w > 0.0f)) continue;  // background: black, alpha 0
        const glm::vec3 rgb = bandMean(acc);
        std::uint8_t* p = out.at(x, y);
        p[0] = toUnorm8(rgb.r);
        p[1] = toUnorm8(rgb.g);
        p[2] = toUnorm8(rgb.b);
        p[3] = 255;
      }
    return out;
  }

 private:
  CompositeJob shape_;
  unsigned threads_;
  RenderStats* stats_;
  /// Per level: sum w_k c, sum w_k; levels k >= 1 then the same with band k - 1's weights
  /// (bandSumSets).
  std::vector<std::vector<glm::vec4>> levels_;
};

}  // namespace

Rgba8Image renderCpu(const CompositeJob& job, const Region& region, unsigned threads,
                     RenderStats* stats) {
  ensureValid(job, region);
  if (job.blend == Blend::kMultiband) {
    CpuMultibandAccumulator acc(job, region, threads, stats);
    acc.add(job);
    return acc.finish();
  }
  const TileBins bins = binWithStats(job, region, stats);
  const Stopwatch t0;
  const std::vector<glm::mat3> R_cam_world = camFromWorld(job);
  const std::vector<glm::vec3> inv_gain = inverseGains(job);
  Rgba8Image out(region.width, region.height);
  parallelFor(bins.tileCount(), threads, [&](std::size_t t) {
    // A tile's sums live only while its pixels are computed: no region-sized accumulator.
    std::array<glm::vec4, std::size_t(kTileWidth) * kTileHeight> tile{};
    const int tx = int(t % bins.tiles_x), ty = int(t / bins.tiles_x);
    auto sum = [&](int x, int y) -> glm::vec4& {
      return tile[std::size_t(y - ty * kTileHeight) * kTileWidth +
                  std::size_t(x - tx * kTileWidth)];
    };
    accumulateTile(job, region, bins, R_cam_world, inv_gain, t, sum);
    for (int y = ty * kTileHeight; y < std::min((ty + 1) * kTileHeight, region.height); ++y)
      for (int x = tx * kTileWidth; x < std::min((tx + 1) * kTileWidth, region.width); ++x)
        storePixel(sum(x, y), job.blend, out.at(x, y));
  });
  if (stats) stats->gpu_s += t0.seconds();
  return out;
}

CpuRenderer::CpuRenderer(unsigned threads)
    : threads_(threads ? threads : std::max(1u, std::thread::hardware_concurrency())) {}

Rgba8Image CpuRenderer::render(const CompositeJob& job, const Region& region, RenderStats* stats) {
  return renderCpu(job, region, threads_, stats);
}

std::unique_ptr<FrameAccumulator> CpuRenderer::accumulate(const CompositeJob& shape,
                                                          const Region& region, std::size_t,
                                                          RenderStats* stats) {
  if (shape.blend == Blend::kMultiband)
    return std::make_unique<CpuMultibandAccumulator>(shape, region, threads_, stats);
  return std::make_unique<CpuAccumulator>(shape, region, threads_, stats);
}

std::string CpuRenderer::description() const {
  return "CPU reference (" + std::to_string(threads_) + " threads)";
}

}  // namespace ukfpano::render
