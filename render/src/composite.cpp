#include "ukfpano/render/composite.hpp"

#include "ukfpano/core/ensure.hpp"

namespace ukfpano::render {

void ensureValidGeometry(const PanoramaSpec& pano, const CameraModel& camera,
                         const Region& region) {
  UKFPANO_ENSURE(pano.width > 0 && pano.height > 0);
  UKFPANO_ENSURE(camera.width > 0 && camera.height > 0);
  // A lens model carries its limit (makeLens); cameraModelProblem() is the full check.
  UKFPANO_ENSURE(camera.kind == CameraKind::kPinhole || camera.kind == CameraKind::kEquiangular ||
                 camera.limit > 0);
  UKFPANO_ENSURE(region.x >= 0 && region.y >= 0 && region.width > 0 && region.height > 0);
  UKFPANO_ENSURE(region.x + region.width <= pano.width);
  UKFPANO_ENSURE(region.y + region.height <= pano.height);
}

void ensureValid(const CompositeJob& job, const Region& region) {
  ensureValidGeometry(job.pano, job.camera, region);
  UKFPANO_ENSURE(job.frames != nullptr);
  UKFPANO_ENSURE(job.frame_index.size() == job.R_world_cam.size());
  UKFPANO_ENSURE(job.camera.width == job.frames->width && job.camera.height == job.frames->height);
  UKFPANO_ENSURE(job.frames->rgba.size() == job.frames->count() * job.frames->frameBytes());
  for (std::uint32_t k : job.frame_index) UKFPANO_ENSURE(k < job.frames->count());
  UKFPANO_ENSURE(job.gain.empty() || job.gain.size() == job.frame_index.size());
}

}  // namespace ukfpano::render
