#include "ukfpano/render/gpu_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <tuple>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/render/composite_stage.hpp"
#include "ukfpano/render/detail/binning.hpp"
#include "ukfpano/render/detail/compute_pipeline.hpp"
#include "ukfpano/render/vulkan_error.hpp"

namespace ukfpano::render {

RenderStats& RenderStats::operator+=(const RenderStats& o) {
  bin_s += o.bin_s;
  upload_s += o.upload_s;
  gpu_s += o.gpu_s;
  readback_s += o.readback_s;
  samples += o.samples;
  batches += o.batches;
  return *this;
}

struct GpuRenderer::Impl {
  const VulkanContext& ctx;
  GpuRenderOptions options;
  CompositeStage stage;

  /// Kept between renders of the same sizes: repeated and streaming renders then touch
  /// memory that is already mapped (on a CPU device the first touch of fresh memory costs as
  /// much as the copy itself).
  struct Resources {
    std::array<std::uint32_t, 6> key{};
    Image out, accum;
    Buffer frames, rotations;
    BufferViewHandle frames_view, rotations_view;
    Buffer readback;
  };
  std::optional<Resources> cache;

  Resources& resources(std::uint32_t W, std::uint32_t H, bool accumulate, std::uint32_t fw,
                       std::uint32_t fh, std::uint32_t batch) {
    const std::array<std::uint32_t, 6> key = {W, H, accumulate, fw, fh, batch};
    if (cache && cache->key == key) return *cache;
    cache.reset();
    Resources r;
    r.key = key;
    r.out = ctx.createImage(VK_FORMAT_R8G8B8A8_UNORM, W, H, 1,
                            VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
    // A float accumulator only when frames come in several batches (16 bytes per pixel).
    r.accum = ctx.createImage(VK_FORMAT_R32G32B32A32_SFLOAT, accumulate ? W : 1, accumulate ? H : 1,
                              1, VK_IMAGE_USAGE_STORAGE_BIT);
    // Frames live in a host-visible texel buffer that the shader reads directly: the upload is
    // one memcpy, with no buffer-to-image copy (on lavapipe that copy cost as much again).
    r.frames = ctx.createBuffer(VkDeviceSize(batch) * fw * fh * 4,
                                VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
    r.frames_view = ctx.createBufferView(r.frames, VK_FORMAT_R8G8B8A8_UNORM);
    r.rotations = ctx.createBuffer(VkDeviceSize(batch) * 3 * sizeof(glm::vec4),
                                   VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
    r.rotations_view = ctx.createBufferView(r.rotations, VK_FORMAT_R32G32B32A32_SFLOAT);
    r.readback = ctx.createBuffer(VkDeviceSize(W) * H * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
    return cache.emplace(std::move(r));
  }

  Impl(const VulkanContext& c, GpuRenderOptions o)
      : ctx(c), options(o), stage({c.physicalDevice(), c.device(), c.queueFamily()}) {}

  std::uint32_t batchSize(const CompositeJob& job) const {
    const std::uint64_t by_budget =
        std::max<std::uint64_t>(1, options.frame_budget_bytes / job.frames->frameBytes());
    std::uint64_t n = std::min<std::uint64_t>(
        by_budget, stage.maxFramesPerBatch(job.frames->width, job.frames->height));
    if (options.max_frames_per_batch) n = std::min<std::uint64_t>(n, options.max_frames_per_batch);
    return std::uint32_t(std::max<std::uint64_t>(1, std::min<std::uint64_t>(n, job.size())));
  }

  Rgba8Image render(const CompositeJob& job, const Region& region, RenderStats& stats) {
    ensureValid(job, region);
    UKFPANO_ENSURE(region.width <= int(ctx.limits().maxImageDimension2D) &&
                   region.height <= int(ctx.limits().maxImageDimension2D));
    Stopwatch t0;
    const TileBins bins = binFrames(job, region);
    stats.bin_s += t0.seconds();
    stats.samples += binnedSamples(bins, region);
    Rgba8Image result(region.width, region.height);
    if (job.size() == 0) return result;

    const std::uint32_t batch = batchSize(job);
    const std::uint32_t batches = std::uint32_t((job.size() + batch - 1) / batch);
    const FrameStack& frames = *job.frames;
    const auto W = std::uint32_t(region.width), H = std::uint32_t(region.height);

    Resources& res = resources(W, H, batches > 1, std::uint32_t(frames.width),
                               std::uint32_t(frames.height), batch);
    Image& out = res.out;
    Image& accum = res.accum;
    Buffer& rotations = res.rotations;
    BufferViewHandle& rotations_view = res.rotations_view;
    Buffer& readback = res.readback;
    const StageParams params{job.pano, job.camera, job.blend, region};
    const auto tiles_y = std::uint32_t(bins.tiles_y);
    // With a progress callback, about ten submissions per batch instead of one.
    const std::uint32_t chunk_rows = options.progress ? std::max(1u, (tiles_y + 9) / 10) : tiles_y;

    for (std::uint32_t b = 0; b < batches; ++b) {
      t0.restart();
      const std::uint32_t begin = b * batch;
      const std::uint32_t count = std::min<std::uint32_t>(batch, std::uint32_t(job.size()) - begin);
      auto* dst = static_cast<std::uint8_t*>(res.frames.mapped);
      for (std::uint32_t i = 0; i < count; ++i)
        std::memcpy(dst + std::size_t(i) * frames.frameBytes(),
                    frames.frame(job.frame_index[begin + i]), frames.frameBytes());
      const std::vector<glm::vec4> rot =
          packRotations(std::span(job.R_world_cam).subspan(begin, count));
      std::memcpy(rotations.mapped, rot.data(), rot.size() * sizeof(glm::vec4));
      const std::vector<std::uint32_t> lists = tileLists(bins, begin, begin + count);
      Buffer tiles = ctx.createBuffer(lists.size() * sizeof(std::uint32_t),
                                      VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
      std::memcpy(tiles.mapped, lists.data(), lists.size() * sizeof(std::uint32_t));
      BufferViewHandle tiles_view = ctx.createBufferView(tiles, VK_FORMAT_R32_UINT);
      stats.upload_s += t0.seconds();

      const CompositeStage::Bindings bindings =
          stage.bind({res.frames_view.get(), rotations_view.get(), tiles_view.get(),
                      accum.view.get(), out.view.get()});
      const bool last = b + 1 == batches;
      const std::uint32_t flags =
          (b > 0 ? kLoadAccumulator : 0u) | (last ? kStoreOutput : kStoreAccumulator);

      t0.restart();
      for (std::uint32_t row0 = 0; row0 < tiles_y; row0 += chunk_rows) {
        const std::uint32_t rows = std::min(chunk_rows, tiles_y - row0);
        const bool first_chunk = row0 == 0, last_chunk = row0 + rows == tiles_y;
        ctx.submitAndWait([&](VkCommandBuffer cmd) {
          if (b == 0 && first_chunk) {
            for (VkImage img : {out.image.get(), accum.image.get()})
              imageBarrier(cmd, img, 1, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL,
                           VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0,
                           VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                           VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
          }
          if (options.roofline)
            stage.recordRoofline(cmd, bindings, params, {0, 0, row0, rows});
          else
            stage.record(cmd, bindings, params, flags, begin, {0, 0, row0, rows});
          if (!last_chunk) return;  // later chunks write other pixels: no dependency
          if (last)
            recordReadback(cmd, out.image.get(), out.extent, readback.buffer.get());
          else
            recordComputeToCompute(cmd);
        });
        if (options.progress) options.progress(b * tiles_y + row0 + rows, batches * tiles_y);
      }
      stats.gpu_s += t0.seconds();
      ++stats.batches;
    }
    t0.restart();
    std::memcpy(result.pixels.data(), readback.mapped, result.pixels.size());
    stats.readback_s += t0.seconds();
    return result;
  }
};

GpuRenderer::GpuRenderer(const VulkanContext& context, GpuRenderOptions options)
    : impl_(std::make_unique<Impl>(context, options)) {}
GpuRenderer::~GpuRenderer() = default;

std::string GpuRenderer::description() const { return "Vulkan on " + impl_->ctx.deviceName(); }

const VulkanContext* GpuRenderer::context() const { return &impl_->ctx; }

Rgba8Image GpuRenderer::render(const CompositeJob& job, const Region& region, RenderStats* stats) {
  RenderStats local;
  Rgba8Image out = impl_->render(job, region, stats ? *stats : local);
  return out;
}

}  // namespace ukfpano::render
