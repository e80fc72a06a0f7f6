#pragma once
/// A compute pipeline from embedded SPIR-V, with one descriptor set and push constants.
#include <cstdint>
#include <span>
#include <vector>

#include "ukfpano/render/vk_handle.hpp"

namespace ukfpano::render {

struct ComputePipeline {
  DescriptorSetLayoutHandle set_layout;
  PipelineLayoutHandle layout;
  ShaderModuleHandle module;
  DescriptorPoolHandle pool;
  VkDescriptorSet set = VK_NULL_HANDLE;  ///< owned by pool
  std::vector<VkDescriptorType> bindings;
};

/// Layout, module, pool and one descriptor set; pipelines per specialization via specialize().
ComputePipeline makeComputeLayout(VkDevice device, std::span<const std::uint32_t> spirv,
                                  std::span<const VkDescriptorType> bindings,
                                  std::uint32_t push_constant_bytes);

PipelineHandle specialize(VkDevice device, const ComputePipeline& p,
                          std::span<const std::uint32_t> constants);

/// One write per binding of the set, in binding order; the caller sets the info pointers.
std::vector<VkWriteDescriptorSet> descriptorWrites(const ComputePipeline& p);

/// Nearest, clamp-to-edge: the shaders read texels with texelFetch and filter themselves.
SamplerHandle makeTexelSampler(VkDevice device);

/// Whole-image layout transition with a full memory dependency between the given stages.
void imageBarrier(VkCommandBuffer cmd, VkImage image, std::uint32_t layers, VkImageLayout from,
                  VkImageLayout to, VkPipelineStageFlags src_stage, VkAccessFlags src_access,
                  VkPipelineStageFlags dst_stage, VkAccessFlags dst_access);

}  // namespace ukfpano::render
