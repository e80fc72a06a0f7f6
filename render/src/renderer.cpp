#include "ukfpano/render/renderer.hpp"

#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/render/vulkan_context.hpp"

namespace ukfpano::render {
namespace {

/// GpuRenderer with the context it renders on; members in this order so that the renderer
/// goes before its device.
class HeadlessGpuRenderer final : public Renderer {
 public:
  explicit HeadlessGpuRenderer(const RendererOptions& o)
      : context_(ContextOptions{o.device, o.validation}),
        gpu_(context_, {.upload = o.upload,
                        .frame_budget_bytes = o.frame_budget_bytes,
                        .progress = o.progress}) {}
  Rgba8Image render(const CompositeJob& job, const Region& region, RenderStats* stats) override {
    return gpu_.render(job, region, stats);
  }
  std::unique_ptr<FrameAccumulator> accumulate(const CompositeJob& shape, const Region& region,
                                               std::size_t expected_frames,
                                               RenderStats* stats) override {
    return gpu_.accumulate(shape, region, expected_frames, stats);
  }
  std::string description() const override { return gpu_.description(); }
  const VulkanContext* context() const override { return &context_; }

 private:
  VulkanContext context_;
  GpuRenderer gpu_;
};

}  // namespace

const char* toString(FrameUpload u) {
  switch (u) {
    case FrameUpload::kAuto:
      return "auto";
    case FrameUpload::kHostVisible:
      return "host-visible";
    case FrameUpload::kStaged:
      return "staged";
  }
  return "?";
}

std::optional<FrameUpload> parseFrameUpload(const std::string& s) {
  for (FrameUpload u : {FrameUpload::kAuto, FrameUpload::kHostVisible, FrameUpload::kStaged})
    if (s == toString(u)) return u;
  return std::nullopt;
}

std::unique_ptr<Renderer> makeRenderer(const RendererOptions& options) {
  if (options.cpu) return std::make_unique<CpuRenderer>();
  return std::make_unique<HeadlessGpuRenderer>(options);
}

}  // namespace ukfpano::render
