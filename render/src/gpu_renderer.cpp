#include "ukfpano/render/gpu_renderer.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <tuple>

#include "composite_spv.h"
#include "compute_pipeline.hpp"
#include "ukfpano/filter/ensure.hpp"
#include "ukfpano/render/binning.hpp"
#include "ukfpano/render/vulkan_error.hpp"

namespace ukfpano::render {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Mirrors `Push` in shaders/composite.comp (std430 push-constant layout).
struct CompositePush {
  float camera[4];
  float pano_size[2];
  float frame_size[2];
  std::int32_t region_origin[2];
  std::int32_t region_size[2];
  float tan_lat_max;
  std::uint32_t flags;
  std::uint32_t tiles_x;
  std::uint32_t entry_base;
  std::uint32_t tile_row_base;
};
static_assert(sizeof(CompositePush) == 68);

enum PushFlags : std::uint32_t { kLoadAccum = 1, kStoreAccum = 2, kStoreOutput = 4 };

constexpr std::array kBindings = {
    VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
    VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE,
    VK_DESCRIPTOR_TYPE_STORAGE_IMAGE};

/// Tile lists of entries [begin, end) only, in the shader's layout: offsets then entries.
std::vector<std::uint32_t> batchLists(const TileBins& bins, std::uint32_t begin,
                                      std::uint32_t end) {
  const std::size_t tiles = bins.tileCount();
  std::vector<std::uint32_t> out(tiles + 1);
  for (std::size_t t = 0; t < tiles; ++t) {
    out[t] = std::uint32_t(out.size());
    for (std::uint32_t e = bins.offsets[t]; e < bins.offsets[t + 1]; ++e)
      if (bins.entries[e] >= begin && bins.entries[e] < end) out.push_back(bins.entries[e]);
  }
  out[tiles] = std::uint32_t(out.size());
  return out;
}

}  // namespace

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
  ComputePipeline layout;
  std::map<std::tuple<Projection, CameraKind, Blend>, PipelineHandle> pipelines;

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
      : ctx(c),
        options(o),
        layout(makeComputeLayout(c.device(), composite_spv, kBindings, sizeof(CompositePush))) {}

  VkPipeline pipeline(const CompositeJob& job) {
    auto key = std::tuple{job.pano.projection, job.camera.kind, job.blend};
    auto it = pipelines.find(key);
    if (it == pipelines.end()) {
      const std::array<std::uint32_t, 5> constants = {
          std::uint32_t(job.pano.projection), std::uint32_t(job.camera.kind),
          std::uint32_t(job.blend), kTileWidth / 8, kTileHeight / 4};
      it = pipelines.emplace(key, specialize(ctx.device(), layout, constants)).first;
    }
    return it->second.get();
  }

  std::uint32_t batchSize(const CompositeJob& job) const {
    const std::uint64_t by_budget =
        std::max<std::uint64_t>(1, options.frame_budget_bytes / job.frames->frameBytes());
    const std::uint64_t texels = std::uint64_t(job.frames->width) * job.frames->height;
    std::uint64_t n =
        std::min<std::uint64_t>(by_budget, ctx.limits().maxTexelBufferElements / texels);
    if (options.max_frames_per_batch) n = std::min<std::uint64_t>(n, options.max_frames_per_batch);
    return std::uint32_t(std::max<std::uint64_t>(1, std::min<std::uint64_t>(n, job.size())));
  }

  void bind(VkBufferView frames, VkBufferView rotations, VkBufferView tiles, const Image& accum,
            const Image& out) const {
    VkDescriptorImageInfo accum_info{VK_NULL_HANDLE, accum.view.get(), VK_IMAGE_LAYOUT_GENERAL};
    VkDescriptorImageInfo out_info{VK_NULL_HANDLE, out.view.get(), VK_IMAGE_LAYOUT_GENERAL};
    std::vector<VkWriteDescriptorSet> w = descriptorWrites(layout);
    w[0].pTexelBufferView = &frames;
    w[1].pTexelBufferView = &rotations;
    w[2].pTexelBufferView = &tiles;
    w[3].pImageInfo = &accum_info;
    w[4].pImageInfo = &out_info;
    vkUpdateDescriptorSets(ctx.device(), std::uint32_t(w.size()), w.data(), 0, nullptr);
  }

  Rgba8Image render(const CompositeJob& job, const Region& region, RenderStats& stats) {
    ensureValid(job, region);
    UKFPANO_ENSURE(region.width <= int(ctx.limits().maxImageDimension2D) &&
                   region.height <= int(ctx.limits().maxImageDimension2D));
    auto t0 = Clock::now();
    const TileBins bins = binFrames(job, region);
    stats.bin_s += since(t0);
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
    const VkPipeline pipe = pipeline(job);
    const auto tiles_y = std::uint32_t(bins.tiles_y);
    // With a progress callback, about ten submissions per batch instead of one.
    const std::uint32_t chunk_rows = options.progress ? std::max(1u, (tiles_y + 9) / 10) : tiles_y;

    for (std::uint32_t b = 0; b < batches; ++b) {
      t0 = Clock::now();
      const std::uint32_t begin = b * batch;
      const std::uint32_t count = std::min<std::uint32_t>(batch, std::uint32_t(job.size()) - begin);
      auto* dst = static_cast<std::uint8_t*>(res.frames.mapped);
      auto* rot = static_cast<glm::vec4*>(rotations.mapped);
      for (std::uint32_t i = 0; i < count; ++i) {
        std::memcpy(dst + std::size_t(i) * frames.frameBytes(),
                    frames.frame(job.frame_index[begin + i]), frames.frameBytes());
        // Row r of R_cam_world is column r of R_world_cam (glm indexes columns).
        for (int r = 0; r < 3; ++r) rot[3 * i + r] = glm::vec4(job.R_world_cam[begin + i][r], 0.0f);
      }
      const std::vector<std::uint32_t> lists = batchLists(bins, begin, begin + count);
      Buffer tiles = ctx.createBuffer(lists.size() * sizeof(std::uint32_t),
                                      VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
      std::memcpy(tiles.mapped, lists.data(), lists.size() * sizeof(std::uint32_t));
      BufferViewHandle tiles_view = ctx.createBufferView(tiles, VK_FORMAT_R32_UINT);
      stats.upload_s += since(t0);

      bind(res.frames_view.get(), rotations_view.get(), tiles_view.get(), accum, out);
      CompositePush push{};
      push.camera[0] = job.camera.fx;
      push.camera[1] = job.camera.fy;
      push.camera[2] = job.camera.cx;
      push.camera[3] = job.camera.cy;
      push.pano_size[0] = float(job.pano.width);
      push.pano_size[1] = float(job.pano.height);
      push.frame_size[0] = float(frames.width);
      push.frame_size[1] = float(frames.height);
      push.region_origin[0] = region.x;
      push.region_origin[1] = region.y;
      push.region_size[0] = region.width;
      push.region_size[1] = region.height;
      push.tan_lat_max = std::tan(job.pano.lat_max_rad);
      push.tiles_x = std::uint32_t(bins.tiles_x);
      push.entry_base = begin;
      const bool last = b + 1 == batches;
      push.flags = (b > 0 ? kLoadAccum : 0u) | (last ? kStoreOutput : kStoreAccum);

      t0 = Clock::now();
      for (std::uint32_t row0 = 0; row0 < tiles_y; row0 += chunk_rows) {
        const std::uint32_t rows = std::min(chunk_rows, tiles_y - row0);
        const bool first_chunk = row0 == 0, last_chunk = row0 + rows == tiles_y;
        push.tile_row_base = row0;
        ctx.submitAndWait([&](VkCommandBuffer cmd) {
          if (b == 0 && first_chunk) {
            for (VkImage img : {out.image.get(), accum.image.get()})
              imageBarrier(cmd, img, 1, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL,
                           VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0,
                           VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                           VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
          }
          vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipe);
          vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout.layout.get(), 0, 1,
                                  &layout.set, 0, nullptr);
          vkCmdPushConstants(cmd, layout.layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof push,
                             &push);
          vkCmdDispatch(cmd, std::uint32_t(bins.tiles_x), rows, 1);
          if (!last_chunk) return;  // later chunks write other pixels: no dependency
          if (last) {
            imageBarrier(cmd, out.image.get(), 1, VK_IMAGE_LAYOUT_GENERAL,
                         VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                         VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_ACCESS_TRANSFER_READ_BIT);
            VkBufferImageCopy copy{};
            copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
            copy.imageExtent = out.extent;
            vkCmdCopyImageToBuffer(cmd, out.image.get(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                                   readback.buffer.get(), 1, &copy);
            VkMemoryBarrier host{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            host.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
            host.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0,
                                 1, &host, 0, nullptr, 0, nullptr);
          } else {
            VkMemoryBarrier next{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            next.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
            next.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                                 VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &next, 0, nullptr, 0,
                                 nullptr);
          }
        });
        if (options.progress) options.progress(b * tiles_y + row0 + rows, batches * tiles_y);
      }
      stats.gpu_s += since(t0);
      ++stats.batches;
    }
    t0 = Clock::now();
    std::memcpy(result.pixels.data(), readback.mapped, result.pixels.size());
    stats.readback_s += since(t0);
    return result;
  }
};

GpuRenderer::GpuRenderer(const VulkanContext& context, GpuRenderOptions options)
    : impl_(std::make_unique<Impl>(context, options)) {}
GpuRenderer::~GpuRenderer() = default;

Rgba8Image GpuRenderer::render(const CompositeJob& job, const Region& region, RenderStats* stats) {
  RenderStats local;
  Rgba8Image out = impl_->render(job, region, stats ? *stats : local);
  return out;
}

}  // namespace ukfpano::render
