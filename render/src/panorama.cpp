#include "ukfpano/render/panorama.hpp"

#include <algorithm>
#include <cstring>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/render/composite_stage.hpp"
#include "ukfpano/render/detail/compute_pipeline.hpp"

namespace ukfpano::render {
namespace {

/// The columns of tiles that hold entries, as at most two ranges [begin, end): a footprint
/// that crosses the +-180 deg seam is split where the longest run of empty columns is not.
std::vector<std::pair<std::uint32_t, std::uint32_t>> occupiedColumns(
    const std::vector<char>& used) {
  const auto n = std::uint32_t(used.size());
  if (std::none_of(used.begin(), used.end(), [](char c) { return c; })) return {};
  // Longest circular run of empty columns.
  std::uint32_t best_len = 0, best_start = 0;
  for (std::uint32_t start = 0; start < n; ++start) {
    if (used[start] || used[(start + n - 1) % n] == 0) continue;  // runs start after a used one
    std::uint32_t len = 0;
    while (len < n && !used[(start + len) % n]) ++len;
    if (len > best_len) best_len = len, best_start = start;
  }
  if (best_len == 0) return {{0, n}};
  const std::uint32_t first = (best_start + best_len) % n;  // first used column after the gap
  const std::uint32_t end = first + (n - best_len);         // one past the last, unwrapped
  if (end <= n) return {{first, end}};
  return {{first, n}, {0, end - n}};
}

}  // namespace

struct Panorama::Impl {
  const VulkanContext& ctx;
  CompositeJob job;  // pano, camera, blend; one frame at a time
  FrameStack one;
  CompositeStage stage;
  Image out, accum;
  Buffer frames, rotations, readback;
  BufferViewHandle frames_view, rotations_view;
  std::size_t count = 0, touched = 0;

  Impl(const VulkanContext& c, const PanoramaSpec& pano, const CameraModel& cam, Blend blend)
      : ctx(c), stage({c.physicalDevice(), c.device(), c.queueFamily()}) {
    UKFPANO_ENSURE(pano.width > 0 && pano.height > 0 && pano.width <= kMaxPanoramaSide &&
                   pano.height <= kMaxPanoramaSide);
    // A growing panorama re-composites a frame's tiles as it arrives; multi-band's collapse
    // needs every band whole (the commands refuse --video with it).
    UKFPANO_ENSURE(blend != Blend::kMultiband);
    job.pano = pano;
    job.camera = cam;
    job.blend = blend;
    one.width = cam.width;
    one.height = cam.height;
    one.ts = {0.0};
    one.rgba.resize(one.frameBytes());
    job.frames = &one;
    job.frame_index = {0};
    job.R_world_cam = {glm::mat3(1.0f)};
    const auto W = std::uint32_t(pano.width), H = std::uint32_t(pano.height);
    out = ctx.createImage(VK_FORMAT_R8G8B8A8_UNORM, W, H, 1,
                          VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT |
                              VK_IMAGE_USAGE_TRANSFER_DST_BIT);
    accum = ctx.createImage(VK_FORMAT_R32G32B32A32_SFLOAT, W, H, 1,
                            VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT);
    frames = ctx.createBuffer(one.frameBytes(), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
    frames_view = ctx.createBufferView(frames, VK_FORMAT_R8G8B8A8_UNORM);
    rotations =
        ctx.createBuffer(3 * sizeof(glm::vec4), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
    rotations_view = ctx.createBufferView(rotations, VK_FORMAT_R32G32B32A32_SFLOAT);
    readback = ctx.createBuffer(VkDeviceSize(W) * H * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
    ctx.submitAndWait([&](VkCommandBuffer cmd) {
      const VkClearColorValue zero{};
      const VkImageSubresourceRange all{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
      for (const Image* img : {&out, &accum}) {
        imageBarrier(cmd, img->image.get(), 1, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL,
                     VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0, VK_PIPELINE_STAGE_TRANSFER_BIT,
                     VK_ACCESS_TRANSFER_WRITE_BIT);
        vkCmdClearColorImage(cmd, img->image.get(), VK_IMAGE_LAYOUT_GENERAL, &zero, 1, &all);
      }
      VkMemoryBarrier clear{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
      clear.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
      clear.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
      vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT,
                           VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &clear, 0, nullptr, 0,
                           nullptr);
    });
  }

  void addFrame(const std::uint8_t* rgba, const glm::mat3& R) {
    std::memcpy(frames.mapped, rgba, one.frameBytes());
    const std::vector<glm::vec4> rot = packRotations(std::span(&R, 1));
    std::memcpy(rotations.mapped, rot.data(), rot.size() * sizeof(glm::vec4));
    job.R_world_cam[0] = R;
    const Region full = job.fullRegion();
    const TileBins bins = binFrames(job, full);
    std::vector<char> used_cols(std::size_t(bins.tiles_x), 0);
    std::uint32_t row_lo = std::uint32_t(bins.tiles_y), row_hi = 0;
    touched = 0;
    for (int ty = 0; ty < bins.tiles_y; ++ty)
      for (int tx = 0; tx < bins.tiles_x; ++tx) {
        const std::size_t t = std::size_t(ty) * bins.tiles_x + tx;
        if (bins.offsets[t + 1] == bins.offsets[t]) continue;
        used_cols[std::size_t(tx)] = 1;
        row_lo = std::min(row_lo, std::uint32_t(ty));
        row_hi = std::max(row_hi, std::uint32_t(ty) + 1);
        ++touched;
      }
    ++count;
    if (touched == 0) return;
    const std::vector<std::uint32_t> lists = tileLists(bins, 0, 1);
    Buffer tiles = ctx.createBuffer(lists.size() * sizeof(std::uint32_t),
                                    VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
    std::memcpy(tiles.mapped, lists.data(), lists.size() * sizeof(std::uint32_t));
    BufferViewHandle tiles_view = ctx.createBufferView(tiles, VK_FORMAT_R32_UINT);
    const CompositeStage::Bindings bindings =
        stage.bind({frames_view.get(), rotations_view.get(), tiles_view.get(), accum.view.get(),
                    out.view.get()});
    const StageParams params{job.pano, job.camera, job.blend, full};
    const std::uint32_t flags =
        kLoadAccumulator | kStoreAccumulator | kStoreOutput | kSkipEmptyTiles;
    ctx.submitAndWait([&](VkCommandBuffer cmd) {
      for (const auto& [c0, c1] : occupiedColumns(used_cols))
        stage.record(cmd, bindings, params, flags, 0, {c0, c1 - c0, row_lo, row_hi - row_lo});
      recordComputeToCompute(cmd);
    });
  }

  Rgba8Image snapshot() {
    ctx.submitAndWait([&](VkCommandBuffer cmd) {
      recordReadback(cmd, out.image.get(), out.extent, readback.buffer.get());
      imageBarrier(cmd, out.image.get(), 1, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                   VK_IMAGE_LAYOUT_GENERAL, VK_PIPELINE_STAGE_TRANSFER_BIT,
                   VK_ACCESS_TRANSFER_READ_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                   VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
    });
    Rgba8Image img(job.pano.width, job.pano.height);
    std::memcpy(img.pixels.data(), readback.mapped, img.pixels.size());
    return img;
  }
};

Panorama::Panorama(const VulkanContext& context, const PanoramaSpec& pano,
                   const CameraModel& camera, Blend blend)
    : impl_(std::make_unique<Impl>(context, pano, camera, blend)) {}
Panorama::~Panorama() = default;
void Panorama::addFrame(const std::uint8_t* rgba, const glm::mat3& R_world_cam) {
  impl_->addFrame(rgba, R_world_cam);
}
Rgba8Image Panorama::snapshot() { return impl_->snapshot(); }
std::size_t Panorama::frameCount() const { return impl_->count; }
std::size_t Panorama::lastTilesTouched() const { return impl_->touched; }

}  // namespace ukfpano::render
