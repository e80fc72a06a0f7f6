#pragma once
/// A compute pipeline from embedded SPIR-V, with one descriptor set and push constants.
#include <cstdint>
#include <span>
#include <vector>

#include "ukfpano/render/detail/vk_handle.hpp"

namespace ukfpano::render {

struct ComputePipeline {
  DescriptorSetLayoutHandle set_layout;
  PipelineLayoutHandle layout;
  ShaderModuleHandle module;
  DescriptorPoolHandle pool;  ///< room for max_sets sets, each freeable on its own
  std::vector<VkDescriptorType> bindings;
};

/// Layout, module and a descriptor pool for up to max_sets sets; pipelines per specialization
/// via specialize(), sets via allocateSet().
ComputePipeline makeComputeLayout(VkDevice device, std::span<const std::uint32_t> spirv,
                                  std::span<const VkDescriptorType> bindings,
                                  std::uint32_t push_constant_bytes, std::uint32_t max_sets = 1);

/// Throws VulkanError (VK_ERROR_OUT_OF_POOL_MEMORY) when the pool's sets are all in use.
VkDescriptorSet allocateSet(VkDevice device, const ComputePipeline& p);

PipelineHandle specialize(VkDevice device, const ComputePipeline& p,
                          std::span<const std::uint32_t> constants);

/// One write per binding of `set`, in binding order; the caller sets the info pointers.
std::vector<VkWriteDescriptorSet> descriptorWrites(const ComputePipeline& p, VkDescriptorSet set);

/// Nearest, clamp-to-edge: the shaders read texels with texelFetch and filter themselves.
SamplerHandle makeTexelSampler(VkDevice device);

/// Whole-image layout transition with a full memory dependency between the given stages.
void imageBarrier(VkCommandBuffer cmd, VkImage image, std::uint32_t layers, VkImageLayout from,
                  VkImageLayout to, VkPipelineStageFlags src_stage, VkAccessFlags src_access,
                  VkPipelineStageFlags dst_stage, VkAccessFlags dst_access);

/// Copies `image` (GENERAL, written by a shader) into a host-visible buffer and makes it
/// visible to the host; `image` is left in TRANSFER_SRC_OPTIMAL.
void recordReadback(VkCommandBuffer cmd, VkImage image, VkExtent3D extent, VkBuffer readback);

}  // namespace ukfpano::render
