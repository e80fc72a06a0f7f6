#pragma once
/// What a panorama render is asked to do, independent of where it runs (GPU or CPU).
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "ukfpano/render/geometry.hpp"
#include "ukfpano/render/image.hpp"

namespace ukfpano::render {

/// A rectangle of the full panorama, in pixels. Large panoramas render region by region.
struct Region {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
};

struct CompositeJob {
  PanoramaSpec pano;
  CameraModel camera;
  Blend blend = Blend::kFeather;
  const FrameStack* frames = nullptr;
  /// Frames to composite, oldest first (`latest` lets later entries win): index into frames.
  std::vector<std::uint32_t> frame_index;
  /// R_world_cam of each entry of frame_index.
  std::vector<glm::mat3> R_world_cam;

  std::size_t size() const { return frame_index.size(); }
  Region fullRegion() const { return {0, 0, pano.width, pano.height}; }
};

/// Contract checks shared by both renderers: sizes in range, one rotation per entry, frames
/// of the camera's size, the region inside the panorama.
void ensureValid(const CompositeJob& job, const Region& region);

}  // namespace ukfpano::render
