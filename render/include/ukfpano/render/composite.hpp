#pragma once
/// What a panorama render is asked to do, independent of where it runs (GPU or CPU).
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "ukfpano/core/image.hpp"
#include "ukfpano/render/geometry.hpp"
#include "ukfpano/render/photometric.hpp"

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
  /// Exposure compensation (render/photometric.hpp): each sample of entry k is multiplied by
  /// (1 / gain[k]) / V(r). Off (the default), the job renders as it did before photometric
  /// models; on with gain 1 and no fall-off it gives the same bits (tested).
  bool compensate = false;
  /// Per entry of frame_index when compensating: the frame's gain (empty: every gain 1).
  std::vector<glm::vec3> gain;
  Vignetting vignetting;  ///< when compensating

  std::size_t size() const { return frame_index.size(); }
  Region fullRegion() const { return {0, 0, pano.width, pano.height}; }
};

/// Where the time of a render went.
struct RenderStats {
  double bin_s = 0;           ///< CPU tile binning
  double upload_s = 0;        ///< filling staging memory (frames, rotations, tile lists)
  double gpu_s = 0;           ///< submitted work: copies, dispatches, readback copy
  double readback_s = 0;      ///< copying the result out of mapped memory
  std::uint64_t samples = 0;  ///< pixel-frame pairs tested (binned)
  int batches = 0;
  RenderStats& operator+=(const RenderStats& o);
  double total_s() const { return bin_s + upload_s + gpu_s + readback_s; }
};

/// Contract checks shared by both renderers: sizes in range, one rotation per entry, frames
/// of the camera's size, the region inside the panorama.
void ensureValid(const CompositeJob& job, const Region& region);
/// The geometric part only (binning needs no frames): positive sizes, region inside.
void ensureValidGeometry(const PanoramaSpec& pano, const CameraModel& camera, const Region& region);

}  // namespace ukfpano::render
