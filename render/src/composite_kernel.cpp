#include "composite_kernel.hpp"

#include <cmath>
#include <cstdlib>

#include "composite_spv.h"

namespace ukfpano::render {
namespace {

constexpr std::array kBindings = {
    VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
    VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE,
    VK_DESCRIPTOR_TYPE_STORAGE_IMAGE};

}  // namespace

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

CompositeKernel::CompositeKernel(const VulkanContext& ctx)
    : ctx_(ctx),
      layout_(makeComputeLayout(ctx.device(), composite_spv, kBindings, sizeof(CompositePush))) {}

VkPipeline CompositeKernel::pipeline(Projection p, CameraKind c, Blend b, bool roofline) {
  const auto key = std::tuple{p, c, b, roofline};
  auto it = pipelines_.find(key);
  if (it == pipelines_.end()) {
    const std::array<std::uint32_t, 5> constants = {
        std::uint32_t(p), std::uint32_t(c), std::uint32_t(b), kTileWidth / 8, kTileHeight / 4};
    it = pipelines_.emplace(key, specialize(ctx_.device(), layout_, constants)).first;
  }
  return it->second.get();
}

void CompositeKernel::bind(VkBufferView frames, VkBufferView rotations, VkBufferView tiles,
                           const Image& accum, const Image& out) const {
  VkDescriptorImageInfo accum_info{VK_NULL_HANDLE, accum.view.get(), VK_IMAGE_LAYOUT_GENERAL};
  VkDescriptorImageInfo out_info{VK_NULL_HANDLE, out.view.get(), VK_IMAGE_LAYOUT_GENERAL};
  std::vector<VkWriteDescriptorSet> w = descriptorWrites(layout_);
  w[0].pTexelBufferView = &frames;
  w[1].pTexelBufferView = &rotations;
  w[2].pTexelBufferView = &tiles;
  w[3].pImageInfo = &accum_info;
  w[4].pImageInfo = &out_info;
  vkUpdateDescriptorSets(ctx_.device(), std::uint32_t(w.size()), w.data(), 0, nullptr);
}

CompositePush CompositeKernel::push(const PanoramaSpec& pano, const CameraModel& cam,
                                    const Region& region, int tiles_x) {
  CompositePush p{};
  p.camera[0] = cam.fx;
  p.camera[1] = cam.fy;
  p.camera[2] = cam.cx;
  p.camera[3] = cam.cy;
  p.pano_size[0] = float(pano.width);
  p.pano_size[1] = float(pano.height);
  p.frame_size[0] = float(cam.width);
  p.frame_size[1] = float(cam.height);
  p.region_origin[0] = region.x;
  p.region_origin[1] = region.y;
  p.region_size[0] = region.width;
  p.region_size[1] = region.height;
  p.tan_lat_max = std::tan(pano.lat_max_rad);
  p.tiles_x = std::uint32_t(tiles_x);
  return p;
}

void CompositeKernel::dispatch(VkCommandBuffer cmd, VkPipeline pipe, CompositePush push,
                               std::uint32_t col0, std::uint32_t cols, std::uint32_t row0,
                               std::uint32_t rows) const {
  push.tile_col_base = col0;
  push.tile_row_base = row0;
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipe);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_.layout.get(), 0, 1,
                          &layout_.set, 0, nullptr);
  vkCmdPushConstants(cmd, layout_.layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof push, &push);
  vkCmdDispatch(cmd, cols, rows, 1);
}

void CompositeKernel::recordReadback(VkCommandBuffer cmd, const Image& out,
                                     const Buffer& readback) {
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
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &host,
                       0, nullptr, 0, nullptr);
}

void CompositeKernel::computeToCompute(VkCommandBuffer cmd) {
  VkMemoryBarrier next{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  next.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  next.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &next, 0, nullptr, 0, nullptr);
}

}  // namespace ukfpano::render
