#include "ukfpano/render/detail/band_collapse.hpp"

#include <array>

#include "collapse_spv.h"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/render/composite_stage.hpp"

namespace ukfpano::render {
namespace {

constexpr std::array kCollapseBindings = {VK_DESCRIPTOR_TYPE_STORAGE_IMAGE,
                                          VK_DESCRIPTOR_TYPE_STORAGE_IMAGE,
                                          VK_DESCRIPTOR_TYPE_STORAGE_IMAGE};
/// Workgroup of the collapse (specialization constants 0 and 1), one pixel per invocation.
constexpr std::uint32_t kCollapseGroup = 8;

/// Mirrors `Push` in shaders/collapse.comp.
struct CollapsePush {
  std::int32_t fine_size[2];
  std::int32_t coarse_size[2];
  std::uint32_t flags;
};
constexpr std::uint32_t kHasCoarse = 1, kWriteOutput = 2;

}  // namespace

BandCollapse::BandCollapse(VkDevice device, std::uint32_t levels)
    : device_(device),
      layout_(makeComputeLayout(device, collapse_spv, kCollapseBindings, sizeof(CollapsePush),
                                levels)) {
  const std::array<std::uint32_t, 2> group = {kCollapseGroup, kCollapseGroup};
  pipeline_ = specialize(device, layout_, group);
}

BandCollapse::~BandCollapse() { release(); }

void BandCollapse::release() {
  for (VkDescriptorSet s : sets_) vkFreeDescriptorSets(device_, layout_.pool.get(), 1, &s);
  sets_.clear();
}

void BandCollapse::bind(std::span<const Level> levels, VkImageView output) {
  UKFPANO_ENSURE(!levels.empty() && output != VK_NULL_HANDLE);
  release();
  levels_.assign(levels.begin(), levels.end());
  // Dispatch j collapses level k = K - 1 - j into itself (level 0: into the output).
  const int K = int(levels.size());
  for (int k = K - 1; k >= 0; --k) {
    const VkDescriptorSet set = allocateSet(device_, layout_);
    sets_.push_back(set);
    const VkImageView coarse = k + 1 < K ? levels[std::size_t(k) + 1].view : levels[0].view;
    const std::array<VkDescriptorImageInfo, 3> info = {
        VkDescriptorImageInfo{VK_NULL_HANDLE, coarse, VK_IMAGE_LAYOUT_GENERAL},
        VkDescriptorImageInfo{VK_NULL_HANDLE, levels[std::size_t(k)].view, VK_IMAGE_LAYOUT_GENERAL},
        VkDescriptorImageInfo{VK_NULL_HANDLE, output, VK_IMAGE_LAYOUT_GENERAL}};
    std::vector<VkWriteDescriptorSet> w = descriptorWrites(layout_, set);
    for (std::size_t b = 0; b < w.size(); ++b) w[b].pImageInfo = &info[b];
    vkUpdateDescriptorSets(device_, std::uint32_t(w.size()), w.data(), 0, nullptr);
  }
}

void BandCollapse::record(VkCommandBuffer cmd) const {
  UKFPANO_ENSURE(!sets_.empty());
  const int K = int(levels_.size());
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_.get());
  for (std::size_t j = 0; j < sets_.size(); ++j) {
    const int k = K - 1 - int(j);
    const Level& fine = levels_[std::size_t(k)];
    const Level& coarse = k + 1 < K ? levels_[std::size_t(k) + 1] : fine;
    const CollapsePush push{{fine.width, fine.height},
                            {coarse.width, coarse.height},
                            (k + 1 < K ? kHasCoarse : 0u) | (k == 0 ? kWriteOutput : 0u)};
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_.layout.get(), 0, 1,
                            &sets_[j], 0, nullptr);
    vkCmdPushConstants(cmd, layout_.layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof push,
                       &push);
    vkCmdDispatch(cmd, (std::uint32_t(fine.width) + kCollapseGroup - 1) / kCollapseGroup,
                  (std::uint32_t(fine.height) + kCollapseGroup - 1) / kCollapseGroup, 1);
    if (k > 0) recordComputeToCompute(cmd);
  }
}

}  // namespace ukfpano::render
