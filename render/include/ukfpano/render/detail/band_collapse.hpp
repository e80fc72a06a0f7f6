#pragma once
/// The multi-band collapse on the GPU (shaders/collapse.comp): from the coarsest level's
/// accumulator down, each level plus the bilinear EXPAND of the residual of the one below, then
/// level 0 into the RGBA8 output (render::collapseBands is the CPU twin).
#include <vulkan/vulkan.h>

#include <span>
#include <vector>

#include "ukfpano/render/detail/compute_pipeline.hpp"

namespace ukfpano::render {

class BandCollapse {
 public:
  /// levels: the most band images a collapse binds (kMaxBands).
  BandCollapse(VkDevice device, std::uint32_t levels);
  ~BandCollapse();
  BandCollapse(const BandCollapse&) = delete;
  BandCollapse& operator=(const BandCollapse&) = delete;

  /// One image of a level: its view and the level's panorama size (the image of a level k >= 1
  /// is twice as tall: render::bandSumSets).
  struct Level {
    VkImageView view = VK_NULL_HANDLE;
    int width = 0, height = 0;
  };
  /// Descriptor sets for these levels (finest first) and the output; they live until the next
  /// bind() or the destruction, so the recorded commands must complete first.
  void bind(std::span<const Level> levels, VkImageView output);
  /// Records the collapse of the bound levels (all in GENERAL, written by the composite before
  /// a compute-to-compute barrier) into the output (GENERAL), barriers between levels included.
  void record(VkCommandBuffer cmd) const;

 private:
  /// Creation order, so destruction runs pipeline, then layout and pool (sets freed first).
  VkDevice device_;
  ComputePipeline layout_;
  PipelineHandle pipeline_;
  std::vector<Level> levels_;
  std::vector<VkDescriptorSet> sets_;  ///< one per dispatch, coarsest first; freed on rebind
  void release();
};

}  // namespace ukfpano::render
