#pragma once
/// Camera frames rendered from an equirectangular world image (forward mapping), for tests,
/// demos and benchmarks: the inverse of the panorama renderer, same conventions
/// (render/geometry.hpp, docs/conventions.md).
#include <memory>
#include <vector>

#include "ukfpano/core/image.hpp"
#include "ukfpano/filter/imu_types.hpp"
#include "ukfpano/render/geometry.hpp"
#include "ukfpano/render/vulkan_context.hpp"

namespace ukfpano::sim {

struct SynthJob {
  render::CameraModel camera;
  const Rgba8Image* world = nullptr;   ///< equirectangular, width = 2 x height
  std::vector<glm::mat3> R_world_cam;  ///< one per frame
  std::vector<double> ts;              ///< stamped into the FrameStack, one per frame
  /// Rays per pixel side: each pixel averages supersample^2 bilinear world samples spread over
  /// its footprint, which keeps a world image sharper than the camera from aliasing.
  int supersample = 4;
};

/// Appends a frame every 1 / rate_hz over the log's time span (frame k at t0 + k / rate_hz, not
/// a running sum that drifts past the last rotation), stamped ts = t + offset_s (the camera
/// file convention ts = t_capture + offset). Times in tracking gaps longer than max_gap_s get
/// no frame; returns how many.
std::size_t addFramesAlong(SynthJob& job, const RotationLog& log, double rate_hz, double offset_s,
                           double max_gap_s = 0.1);

/// CPU twin of shaders/synth.comp; threads = 0 uses every core.
FrameStack synthesizeCpu(const SynthJob& job, unsigned threads = 0);

class GpuSynthesizer {
 public:
  explicit GpuSynthesizer(const render::VulkanContext& context);
  ~GpuSynthesizer();
  GpuSynthesizer(const GpuSynthesizer&) = delete;
  GpuSynthesizer& operator=(const GpuSynthesizer&) = delete;
  FrameStack render(const SynthJob& job);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ukfpano::sim
