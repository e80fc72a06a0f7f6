#pragma once
/// The panorama composite as a stage of the caller's Vulkan pipeline. Created on the caller's
/// device, it records shaders/composite.comp into a command buffer the caller owns, reading
/// frames, rotations and tile lists from the caller's texel buffers and writing the caller's
/// storage images. It owns its pipelines, layouts and descriptor pool, nothing else: no
/// memory, no queue submission, no barriers. The batch renderer (GpuRenderer) and the
/// streaming Panorama are built on it.
///
/// The interface (bindings, formats, push constants, specialization constants, barriers) is
/// docs/shader-interface.md, version kShaderInterfaceVersion.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <glm/glm.hpp>
#include <map>
#include <memory>
#include <span>
#include <tuple>
#include <vector>

#include "ukfpano/render/composite.hpp"
#include "ukfpano/render/detail/binning.hpp"
#include "ukfpano/render/detail/vk_handle.hpp"

namespace ukfpano::render {

/// Bumped whenever a binding, format, push-constant field or specialization constant changes.
inline constexpr int kShaderInterfaceVersion = 6;

/// The caller's device. The queue family is where the caller will submit the recorded
/// commands; it must support compute.
struct StageDevice {
  VkPhysicalDevice physical_device = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  std::uint32_t queue_family = 0;
};

/// Caller-owned views the stage reads and writes; all must outlive the command buffer's
/// execution. Usage flags and layouts: docs/shader-interface.md.
struct StageResources {
  /// R8G8B8A8_UNORM uniform texel buffer: the batch's frames back to back, row-major,
  /// camera.width * camera.height texels each. Blend kMultiband: an A2B10G10R10_UNORM_PACK32
  /// view of the batch's pyramids (StageParams::band_level).
  VkBufferView frames = VK_NULL_HANDLE;
  /// R32G32B32A32_SFLOAT uniform texel buffer: three texels per frame, the rows of
  /// R_cam_world (packRotations()).
  VkBufferView rotations = VK_NULL_HANDLE;
  /// R32_UINT uniform texel buffer: the tile lists (tileLists()).
  VkBufferView tiles = VK_NULL_HANDLE;
  /// R32G32B32A32_SFLOAT storage image in GENERAL layout, region-sized when a pass loads or
  /// stores the accumulator, any size (1x1) otherwise; a multiband pass needs it twice the
  /// region's height (render::bandSumSets).
  VkImageView accumulator = VK_NULL_HANDLE;
  /// R8G8B8A8_UNORM storage image in GENERAL layout, at least region-sized.
  VkImageView output = VK_NULL_HANDLE;
};

/// What to composite: the panorama, the camera, the blend, and the region of the panorama
/// that the output image holds (pixel (0,0) of the output is region.x, region.y).
struct StageParams {
  PanoramaSpec pano;
  CameraModel camera;
  Blend blend = Blend::kFeather;
  Region region;
  /// Exposure compensation (specialization constant kPhotometric): each sample is multiplied
  /// by the entry's 1 / gain (the w of its rotation texels, packRotations) over V(r) of
  /// `vignetting` (push constant). Off: the shader of interface version 2.
  bool photometric = false;
  Vignetting vignetting = {};
  /// Blend kMultiband only (render/multiband.hpp): the pass composites level `band_level`
  /// (>= 1; level 0 is a feather pass) at that level's panorama (`pano` is
  /// levelPanorama(full, band_level), `region` all of it) into two sets of sums (the
  /// accumulator twice the region's height), reading level band_level of each frame's pyramid
  /// from binding 0, an A2B10G10R10_UNORM_PACK32 view of value / scale (the frame's scale in
  /// the w of its first rotation texel), at texel band_base + i * level texels
  /// (BandLayout::texel of slot 0; i the frame's slot); photometric must be off (compensation
  /// is applied when the pyramid is built).
  int band_level = 0;
  std::uint32_t band_base = 0;
};

/// Pass flags; shaders/composite.comp declares the same names and values
/// (docs/shader-interface.md).
enum StageFlags : std::uint32_t {
  kLoadAccumulator = 1,   ///< start from the accumulator (a later batch)
  kStoreAccumulator = 2,  ///< keep running sums for a later batch
  kStoreOutput = 4,       ///< write the normalised RGBA8 result
  kSkipEmptyTiles = 8,    ///< leave tiles with no frame untouched (streaming updates)
};
/// A render whose frames fit one batch.
inline constexpr std::uint32_t kSinglePass = kStoreOutput;

/// Tiles [col0, col0 + cols) x [row0, row0 + rows) of the region; 0 columns or rows: all.
struct TileRange {
  std::uint32_t col0 = 0, cols = 0;
  std::uint32_t row0 = 0, rows = 0;
};

/// CPU half of the stage: which frames can touch which 32x32 tile of params.region (binning.hpp).
TileBins planTiles(const StageParams& params, std::span<const glm::mat3> R_world_cam);

/// The tile-list buffer contents for frames [begin, end) of a plan: tileCount() + 1 offsets,
/// then global frame indices.
std::vector<std::uint32_t> tileLists(const TileBins& bins, std::uint32_t begin, std::uint32_t end);

/// The rotation buffer contents: three vec4 (xyz: a row of R_cam_world, w: 0) per frame.
std::vector<glm::vec4> packRotations(std::span<const glm::mat3> R_world_cam);
/// The same with the frames' gains (render/photometric.hpp): the w of rows 0, 1, 2 are
/// 1 / gain of red, green, blue (empty gains: 1), which a kPhotometric pipeline multiplies by.
std::vector<glm::vec4> packRotations(std::span<const glm::mat3> R_world_cam,
                                     std::span<const glm::vec3> gains);

class CompositeStage {
 public:
  /// A descriptor set pointing at one StageResources; freed back to the stage's pool on
  /// destruction, so it must outlive every command buffer recorded with it.
  class Bindings {
   public:
    Bindings() = default;
    Bindings(Bindings&& o) noexcept;
    Bindings& operator=(Bindings&& o) noexcept;
    Bindings(const Bindings&) = delete;
    Bindings& operator=(const Bindings&) = delete;
    ~Bindings();
    VkDescriptorSet get() const { return set_; }

   private:
    friend class CompositeStage;
    Bindings(VkDevice device, VkDescriptorPool pool, VkDescriptorSet set)
        : device_(device), pool_(pool), set_(set) {}
    void release();
    VkDevice device_ = VK_NULL_HANDLE;
    VkDescriptorPool pool_ = VK_NULL_HANDLE;
    VkDescriptorSet set_ = VK_NULL_HANDLE;
  };

  /// Checks that the queue family has compute and that the formats support their uses
  /// (throws VulkanError VK_ERROR_FORMAT_NOT_SUPPORTED otherwise). max_bindings: how many
  /// Bindings may be alive at once.
  explicit CompositeStage(const StageDevice& device, std::uint32_t max_bindings = 8);
  ~CompositeStage();
  CompositeStage(const CompositeStage&) = delete;
  CompositeStage& operator=(const CompositeStage&) = delete;

  /// Throws VulkanError (VK_ERROR_OUT_OF_POOL_MEMORY) when max_bindings are alive.
  Bindings bind(const StageResources& resources) const;

  /// Records pipeline, descriptor set, push constants and one dispatch over `tiles` of the
  /// region. first_frame: the global index of the batch's first frame (the frame at texel 0
  /// of the frame and rotation buffers). Pipelines are created on first use per projection,
  /// camera and blend. The caller records the barriers before and after
  /// (docs/shader-interface.md).
  void record(VkCommandBuffer cmd, const Bindings& bindings, const StageParams& params,
              std::uint32_t flags, std::uint32_t first_frame = 0, TileRange tiles = {});

  /// Benchmark only: the roofline variant (each listed frame adds a constant; the image is
  /// meaningless).
  void recordRoofline(VkCommandBuffer cmd, const Bindings& bindings, const StageParams& params,
                      TileRange tiles = {});

  /// Frames of the given size that one batch's frame buffer can hold on this device
  /// (maxTexelBufferElements).
  std::uint64_t maxFramesPerBatch(int frame_width, int frame_height) const;

 private:
  VkPipeline pipeline(const StageParams& params, bool roofline);
  void dispatch(VkCommandBuffer cmd, VkPipeline pipe, const Bindings& bindings,
                const StageParams& params, std::uint32_t flags, std::uint32_t first_frame,
                TileRange tiles) const;

  struct Layout;
  StageDevice device_;
  VkPhysicalDeviceLimits limits_{};
  std::unique_ptr<Layout> layout_;
  std::map<std::tuple<Projection, CameraKind, Blend, bool, bool, int>, PipelineHandle> pipelines_;
};

/// Barrier helpers for the documented transitions, for callers that want them.
/// Shader writes before this are visible to shader reads and writes after it (between batches).
void recordComputeToCompute(VkCommandBuffer cmd);

}  // namespace ukfpano::render
