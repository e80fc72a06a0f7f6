#pragma once
/// The CPU reference renderer: the shader's math in plain C++ (geometry.hpp), one thread per
/// core over the tiles of binFrames. The GPU output is tested against it.
#include "ukfpano/render/renderer.hpp"

namespace ukfpano::render {

/// Bilinear sample of frame `k` at pixel coordinates (u, v) (centres at integers, edges
/// clamped), in [0, 1] per channel like a UNORM texel fetch.
glm::vec4 sampleBilinear(const FrameStack& frames, std::size_t k, glm::vec2 uv);

/// Renders `region` of the job's panorama; threads = 0 uses every core.
Rgba8Image renderCpu(const CompositeJob& job, const Region& region, unsigned threads = 0,
                     RenderStats* stats = nullptr);

/// renderCpu behind the Renderer interface.
class CpuRenderer final : public Renderer {
 public:
  /// threads = 0: one per core.
  explicit CpuRenderer(unsigned threads = 0);
  Rgba8Image render(const CompositeJob& job, const Region& region,
                    RenderStats* stats = nullptr) override;
  /// A float accumulator of the region (16 bytes per pixel), the same per-pixel sums in the
  /// same order as renderCpu.
  std::unique_ptr<FrameAccumulator> accumulate(const CompositeJob& shape, const Region& region,
                                               std::size_t expected_frames = 0,
                                               RenderStats* stats = nullptr) override;
  std::string description() const override;

 private:
  unsigned threads_;
};

}  // namespace ukfpano::render
