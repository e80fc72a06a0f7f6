// Links ukfpano::render from the installed tree: a small CPU reference render.
#include <cstdio>

#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/procedural_world.hpp"
#include "ukfpano/render/synth.hpp"

int main() {
  namespace ur = ukfpano::render;
  const ur::Rgba8Image world = ur::proceduralWorld(256);
  ur::SynthJob synth;
  synth.camera = ur::defaultPinhole();
  synth.world = &world;
  synth.R_world_cam = {glm::mat3(1.0f)};
  synth.ts = {0.0};
  synth.supersample = 1;
  const ur::FrameStack frames = ur::synthesizeCpu(synth);
  ur::CompositeJob job;
  job.pano = {256, 128};
  job.camera = synth.camera;
  job.frames = &frames;
  job.frame_index = {0};
  job.R_world_cam = synth.R_world_cam;
  const ur::Rgba8Image pano = ur::renderCpu(job, job.fullRegion());
  std::printf("render_cpu: %zu of %d pixels covered by one frame\n", pano.coveredPixels(),
              pano.width * pano.height);
  return pano.coveredPixels() > 0 ? 0 : 1;
}
