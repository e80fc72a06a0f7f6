#pragma once
/// The Vulkan compute renderer (shaders/composite.comp). Frames, rotations and tile lists go to
/// the GPU as texel buffers, a batch of frames at a time; the panorama region comes back in one
/// copy. Batches are as large as the device allows. Frames reach the shader one of two ways
/// (FrameUpload), picked from the device's memory properties.
#include <cstdint>
#include <functional>
#include <memory>

#include "ukfpano/render/renderer.hpp"
#include "ukfpano/render/vulkan_context.hpp"

namespace ukfpano::render {

struct GpuRenderOptions {
  FrameUpload upload = FrameUpload::kAuto;
  /// Upper bound on frame memory per batch; frames beyond it go to later batches, which add
  /// into a float accumulator image.
  std::uint64_t frame_budget_bytes = 512ull << 20;
  /// Upper bound on frames per batch (0: the device's maxImageArrayLayers).
  std::uint32_t max_frames_per_batch = 0;
  /// Called as work completes (done and total in tile rows, over all batches); when set, each
  /// batch is dispatched in about ten pieces so that long renders report as they go.
  std::function<void(std::size_t done, std::size_t total)> progress = {};
  /// Benchmark only: run the roofline variant of the shader (same dispatch, each listed frame
  /// adds a constant instead of being projected and sampled). The image is meaningless.
  bool roofline = false;
};

/// Renders on `context`, which must outlive it.
class GpuRenderer final : public Renderer {
 public:
  explicit GpuRenderer(const VulkanContext& context, GpuRenderOptions options = {});
  ~GpuRenderer() override;
  GpuRenderer(const GpuRenderer&) = delete;
  GpuRenderer& operator=(const GpuRenderer&) = delete;

  /// Renders `region` (at most 16384 on a side) of the job's panorama.
  Rgba8Image render(const CompositeJob& job, const Region& region,
                    RenderStats* stats = nullptr) override;
  /// Frames are gathered into the batch buffer (sized by the frame budget) and dispatched when
  /// it is full or at finish(); only one accumulator of a renderer may be alive at a time.
  std::unique_ptr<FrameAccumulator> accumulate(const CompositeJob& shape, const Region& region,
                                               std::size_t expected_frames = 0,
                                               RenderStats* stats = nullptr) override;
  std::string description() const override;
  /// The path in use: kHostVisible or kStaged, never kAuto.
  FrameUpload upload() const;
  const VulkanContext* context() const override;

  struct Impl;  ///< gpu_renderer.cpp (its accumulators share the renderer's buffers)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace ukfpano::render
