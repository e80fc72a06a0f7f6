#pragma once
/// shaders/composite.comp on the C++ side: its push constants, descriptor set and pipelines
/// per specialization, and the commands around a dispatch. Shared by the batch renderer and
/// the streaming panorama, so both run the same shader the same way.
#include <array>
#include <cstdint>
#include <map>
#include <tuple>
#include <vector>

#include "compute_pipeline.hpp"
#include "ukfpano/render/binning.hpp"
#include "ukfpano/render/vulkan_context.hpp"

namespace ukfpano::render {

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
  std::uint32_t tile_col_base;
};
static_assert(sizeof(CompositePush) == 72);

enum CompositeFlags : std::uint32_t {
  kLoadAccum = 1,
  kStoreAccum = 2,
  kStoreOutput = 4,
  kSkipEmptyTiles = 8,  ///< leave tiles with no frame untouched (streaming updates)
};

/// Tile lists of entries [begin, end) only, in the shader's layout: offsets then entries.
std::vector<std::uint32_t> batchLists(const TileBins& bins, std::uint32_t begin, std::uint32_t end);

class CompositeKernel {
 public:
  explicit CompositeKernel(const VulkanContext& ctx);

  /// roofline: the benchmark variant (see kRoofline in the shader).
  VkPipeline pipeline(Projection p, CameraKind c, Blend b, bool roofline = false);

  /// Points the descriptor set at the given resources (valid until the next bind).
  void bind(VkBufferView frames, VkBufferView rotations, VkBufferView tiles, const Image& accum,
            const Image& out) const;

  /// Everything but flags, entry_base and the tile bases.
  static CompositePush push(const PanoramaSpec& pano, const CameraModel& cam, const Region& region,
                            int tiles_x);

  /// Binds and dispatches tiles [col0, col0 + cols) x [row0, row0 + rows) of the region.
  void dispatch(VkCommandBuffer cmd, VkPipeline pipe, CompositePush push, std::uint32_t col0,
                std::uint32_t cols, std::uint32_t row0, std::uint32_t rows) const;

  /// Copies `out` (GENERAL, written by the shader) into a host-visible buffer and makes it
  /// visible to the host; `out` is left in TRANSFER_SRC_OPTIMAL.
  static void recordReadback(VkCommandBuffer cmd, const Image& out, const Buffer& readback);

  /// Shader writes before this are visible to the shader after it.
  static void computeToCompute(VkCommandBuffer cmd);

 private:
  const VulkanContext& ctx_;
  ComputePipeline layout_;
  std::map<std::tuple<Projection, CameraKind, Blend, bool>, PipelineHandle> pipelines_;
};

}  // namespace ukfpano::render
