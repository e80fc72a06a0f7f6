#pragma once
/// One interface for the two renderers of a CompositeJob: the Vulkan compute renderer
/// (GpuRenderer) and the CPU reference of the same math (CpuRenderer). Both return the same
/// image for the same job (tested to within one level on 99.9 % of covered pixels).
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "ukfpano/core/image.hpp"
#include "ukfpano/render/composite.hpp"

namespace ukfpano::render {

class VulkanContext;

/// One region of a panorama composited from frames that arrive batch by batch (streaming:
/// each batch can be dropped once add() returns). The result is bit for bit the renderer's
/// render() of one job holding every batch's entries in order (tested).
class FrameAccumulator {
 public:
  virtual ~FrameAccumulator() = default;
  /// Composites the entries of `batch` after those of every earlier batch. Its pano, camera
  /// and blend are those the accumulator was made for; batch.frames may be freed on return.
  virtual void add(const CompositeJob& batch) = 0;
  /// The region (alpha 0 where no frame landed); called once, after the last add().
  virtual Rgba8Image finish() = 0;
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  /// Renders `region` (at most kMaxPanoramaSide on a side) of the job's panorama.
  virtual Rgba8Image render(const CompositeJob& job, const Region& region,
                            RenderStats* stats = nullptr) = 0;
  /// An accumulator for `region` of panoramas like `shape` (its pano, camera and blend; its
  /// frames and entries are ignored). expected_frames (0: unknown) sizes the buffers and the
  /// progress total; stats, when given, must outlive the accumulator.
  virtual std::unique_ptr<FrameAccumulator> accumulate(const CompositeJob& shape,
                                                       const Region& region,
                                                       std::size_t expected_frames = 0,
                                                       RenderStats* stats = nullptr) = 0;
  /// For logs: "Vulkan on <device>" or "CPU reference (<n> threads)".
  virtual std::string description() const = 0;
  /// The device this renderer runs on, for work that shares it (streaming, synthesis);
  /// nullptr for the CPU reference.
  virtual const VulkanContext* context() const { return nullptr; }
};

/// How frames reach the shader.
enum class FrameUpload {
  /// kHostVisible where some memory is both device-local and host-visible, else kStaged.
  kAuto,
  /// The host writes the batch into a host-visible texel buffer that the shader reads: one
  /// memcpy, nothing else (lavapipe, integrated GPUs: there a copy would only add work).
  kHostVisible,
  /// The host writes the batch into a host-visible staging buffer, the device copies it into a
  /// device-local texel buffer and composites from there (discrete GPUs). Two sets of buffers
  /// take turns, so the host fills one batch while the device copies and composites the
  /// previous one.
  kStaged,
};
const char* toString(FrameUpload u);
/// "auto", "host-visible", "staged"; nullopt for anything else.
std::optional<FrameUpload> parseFrameUpload(const std::string& s);

struct RendererOptions {
  bool cpu = false;           ///< the CPU reference instead of Vulkan
  std::optional<int> device;  ///< Vulkan device index (VulkanContext::listDevices)
  bool validation = false;    ///< Khronos validation layer
  /// GPU only: called as tiles complete (done and total tile rows of the current render).
  std::function<void(std::size_t done, std::size_t total)> progress = {};
  /// GPU only: frame memory per dispatch (GpuRenderOptions::frame_budget_bytes).
  std::uint64_t frame_budget_bytes = 512ull << 20;
  /// GPU only: how frames reach the shader (GpuRenderOptions::upload).
  FrameUpload upload = FrameUpload::kAuto;
};

/// The Vulkan renderer on a headless context of its own, or the CPU reference (options.cpu).
/// Throws NoVulkanDevice when there is no usable device (a caller may then ask for the CPU).
std::unique_ptr<Renderer> makeRenderer(const RendererOptions& options);

}  // namespace ukfpano::render
