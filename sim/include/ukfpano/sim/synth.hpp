#pragma once
/// Camera frames rendered from an equirectangular world image (forward mapping), for tests,
/// demos and benchmarks: the inverse of the panorama renderer, same conventions
/// (render/geometry.hpp, docs/conventions.md).
#include <cstdint>
#include <memory>
#include <vector>

#include "ukfpano/core/image.hpp"
#include "ukfpano/filter/imu_types.hpp"
#include "ukfpano/render/geometry.hpp"
#include "ukfpano/render/photometric.hpp"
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

/// Multiplies frame k of `frames` by model.gain(k) and every pixel by the vignetting
/// V(r) at its centre (render/photometric.hpp), rounding to the nearest level and clipping at
/// 0 and 255 as a camera's sensor would: what a camera with that exposure and lens fall-off
/// would have recorded (synth --gains --vignetting). Contract: frames of `camera`'s size, at
/// most one gain per frame, positive gains, !vignettingProblem(camera, model.vignetting).
void applyPhotometric(FrameStack& frames, const render::CameraModel& camera,
                      const render::PhotometricModel& model, unsigned threads = 0);

/// `count` log-normal gains exp(sigma n), n standard normal (Box-Muller on std::mt19937(seed),
/// so every compiler and standard library draws the same), grey (equal channels): the
/// issue's per-frame exposure changes (sigma 0.15) without a gains file.
std::vector<glm::vec3> logNormalGains(std::size_t count, double sigma, std::uint32_t seed);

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
