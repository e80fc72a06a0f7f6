#pragma once
/// A panorama that grows frame by frame (real-time stitching): each addFrame() uploads one
/// frame and re-composites only the tiles its footprint touches, on the GPU, with the batch
/// renderer's shader. For `latest` blending the final image equals GpuRenderer's output for
/// the same frames in the same order (tested); `feather` keeps running weighted sums.
#include <cstdint>
#include <memory>

#include "ukfpano/render/composite.hpp"
#include "ukfpano/render/vulkan_context.hpp"

namespace ukfpano::render {

class Panorama {
 public:
  /// pano: at most 16384 on a side; frames must be camera.width x camera.height RGBA.
  Panorama(const VulkanContext& context, const PanoramaSpec& pano, const CameraModel& camera,
           Blend blend);
  ~Panorama();
  Panorama(const Panorama&) = delete;
  Panorama& operator=(const Panorama&) = delete;

  /// Composites one frame (row-major RGBA, camera size) seen with rotation R_world_cam.
  void addFrame(const std::uint8_t* rgba, const glm::mat3& R_world_cam);

  /// The panorama so far (alpha 0 where no frame has been).
  Rgba8Image snapshot();

  std::size_t frameCount() const;
  /// Tiles re-composited by the last addFrame (its footprint), for statistics.
  std::size_t lastTilesTouched() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ukfpano::render
