// Links ukfpano::render from the installed tree: a small CPU reference render of one frame
// through the Renderer interface and the stitching facade.
#include <cstdio>

#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/stitch.hpp"

int main() {
  namespace ur = ukfpano::render;
  const ur::CameraModel camera = ur::defaultPinhole();
  ukfpano::FrameStack frames;
  frames.width = camera.width;
  frames.height = camera.height;
  frames.ts = {0.0};
  frames.rgba.assign(frames.frameBytes(), 200);
  ukfpano::RotationLog log;  // identity around t = 0: the camera looks along world +x
  log.t = {-0.05, 0.05};
  log.q_world_body = {ukfpano::Quat::Identity(), ukfpano::Quat::Identity()};
  log.valid = {true, true};
  const ur::StitchPlan plan = ur::planStitch(frames, camera, log, {.pano = {256, 128}});
  ur::CpuRenderer renderer;
  const ukfpano::Rgba8Image pano = ur::stitch(renderer, plan.job);
  std::printf("render_cpu: %zu of %d pixels covered by one frame (%s)\n", pano.coveredPixels(),
              pano.width * pano.height, renderer.description().c_str());
  return pano.coveredPixels() > 0 ? 0 : 1;
}
