#pragma once
/// What the render, synth, bench render and demo commands share: camera files, rotation
/// sources, camera models, the Vulkan context and the GPU-or-CPU backend.
#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "ukfpano/filter/imu_types.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/render/composite.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/render/vulkan_context.hpp"

namespace ukfpano::app {

render::FrameStack toFrameStack(io::CameraFrames&& frames);
io::CameraFrames toCameraFrames(const render::FrameStack& frames);

/// Exactly one of --rotations (estimate CSV), --vicon (viconRotN.mat, faults marked invalid),
/// --imu (raw IMU, filtered here with the shipped calibration and parameters).
struct RotationSource {
  std::string rotations, vicon, imu;
  void addOptions(CLI::App& c);
  RotationLog load() const;
};

/// --camera and optional intrinsics; defaults are the data README's models for 320 x 240.
struct CameraOptions {
  std::string kind = "pinhole";
  std::optional<float> fx, fy, cx, cy;
  void addOptions(CLI::App& c);
  /// The model for frames of width x height; InputError naming `source` when the frames are
  /// not 320 x 240 and no intrinsics were given.
  render::CameraModel model(int width, int height, const std::string& source) const;
};

/// Photo Sphere XMP for an equirectangular panorama (viewers show it as a sphere), else "".
std::string panoramaXmp(const render::PanoramaSpec& pano);

/// --cpu, --device, --validation.
struct BackendOptions {
  bool cpu = false;
  std::optional<int> device;
  bool validation = false;
  void addOptions(CLI::App& c);
};

/// The GPU renderer on a headless context (device printed to stderr), or the CPU reference.
class Backend {
 public:
  explicit Backend(const BackendOptions& o);
  ~Backend();
  bool onGpu() const { return gpu_ != nullptr; }
  const render::VulkanContext* context() const { return context_.get(); }
  std::string deviceName() const;

  /// The whole panorama in one region (at most 16384 x 8192).
  render::Rgba8Image render(const render::CompositeJob& job, render::RenderStats* stats);

  /// Renders straight into an image file. Panoramas within one region are rendered whole;
  /// larger ones (or any, when `bands` asks for it) band by band of `bands.rows` rows, each
  /// band in regions at most `bands.region_width` wide, and streamed to the file, so memory
  /// stays bounded by one band. Progress on stderr per band. Returns the covered fraction.
  struct Bands {
    int rows = 2048;
    int region_width = render::kMaxPanoramaSide;
    bool force = false;
  };
  double renderToFile(const render::CompositeJob& job, const std::filesystem::path& out,
                      const Bands& bands, render::RenderStats* stats);

 private:
  /// Prints "render: N %" on stderr once a render has run for a second, every 10 %.
  void reportProgress(std::size_t done, std::size_t total);

  std::unique_ptr<render::VulkanContext> context_;
  std::unique_ptr<render::GpuRenderer> gpu_;
  std::chrono::steady_clock::time_point started_;
  int reported_percent_ = 0;
};

}  // namespace ukfpano::app
