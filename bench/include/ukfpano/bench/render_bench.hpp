#pragma once
/// `ukfpano bench render`: a fixed stitching workload (frames of the procedural world along a
/// hand-held sweep) timed on the GPU path, its roofline variant and the CPU reference, plus
/// streaming. Figures, never tests.
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>

#include "ukfpano/render/geometry.hpp"
#include "ukfpano/render/renderer.hpp"

namespace ukfpano::bench {

struct RenderBenchOptions {
  int frames = 1000;
  int width = 4096;  ///< height = width / 2
  render::Blend blend = render::Blend::kFeather;
  int repeats = 3;      ///< timed GPU runs after one warm-up
  int cpu_repeats = 1;  ///< timed CPU reference runs (0: none)
  /// Sizes 1024-16384 x 100-2000 frames x both blends instead of the one workload (the CPU
  /// reference only where it takes under a minute).
  bool matrix = false;
  std::optional<int> device;
  render::FrameUpload upload = render::FrameUpload::kAuto;  ///< for both GPU variants
  /// Also time the exposure compensation (the compensated render alternating with the plain
  /// one) and its estimate from the frames.
  bool exposure = false;
};

/// The report (benchmark, workload, device, results[], streaming); `row` is called with each
/// entry of results[] as it completes.
nlohmann::json renderBenchmark(const RenderBenchOptions& options,
                               const std::function<void(const nlohmann::json& row)>& row = {});

}  // namespace ukfpano::bench
