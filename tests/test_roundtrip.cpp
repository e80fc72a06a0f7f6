// Must-show round trips on the real world photo: synth -> render with the same rotations, and
// the shared fixture (rendered independently of this project) with its known clock offset.
#include "render_support.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/stitch.hpp"

namespace ukfpano::test {
namespace {

using namespace ukfpano::render;
using namespace ukfpano::sim;

/// The acceptance level for a stitched panorama against the world photo.
constexpr double kMinPsnrDb = 35.0;

std::filesystem::path worldFile() { return dataDir() / "worlds/jordan_pond_4096x2048.jpg"; }

/// What `ukfpano render` does: default prefilter, feather blend, 2048 x 1024 equirect; PSNR
/// against the world resized by area averaging, over covered pixels.
double renderAndScore(FrameStack frames, const RotationLog& log, double offset_s,
                      std::size_t* used) {
  sharpenFrames(frames, kDefaultSharpen);
  const StitchPlan plan = planStitch(frames, defaultPinhole(), log,
                                     {.pano = {2048, 1024}, .time_offset_s = offset_s});
  *used = plan.job.size();
  GpuRenderer gpu(*gpuContext());
  const Rgba8Image pano = stitch(gpu, plan.job);
  const Rgba8Image world = media::resizeArea(media::readImage(worldFile()), 2048, 1024);
  return media::psnrWhereCovered(pano, world, pano);
}

TEST(RoundTrip, SynthThenRenderMatchesTheWorld) {
  UKFPANO_REQUIRE_DATA(worldFile());
  UKFPANO_REQUIRE_DATA(viconFile(8));
  UKFPANO_REQUIRE_GPU();
  const RotationLog log = io::loadVicon(viconFile(8)).rotations;
  const Rgba8Image world = media::readImage(worldFile());
  SynthJob s;
  s.camera = defaultPinhole();
  s.world = &world;
  addFramesAlong(s, log, 2.0, 0.0);
  GpuSynthesizer synth(*gpuContext());
  const FrameStack frames = synth.render(s);
  std::size_t used = 0;
  const double psnr = renderAndScore(frames, log, 0.0, &used);
  EXPECT_EQ(used, frames.count());
  EXPECT_GE(psnr, kMinPsnrDb);
  std::printf("synth -> render PSNR %.2f dB over %zu frames\n", psnr, used);
  expectNoValidationMessages();
}

TEST(RoundTrip, SharedFixtureWithItsClockOffsetMatchesTheWorld) {
  const auto fixture = dataDir() / "synthetic/cam8_jordan_pond_1hz.mat";
  UKFPANO_REQUIRE_DATA(fixture);
  UKFPANO_REQUIRE_DATA(worldFile());
  UKFPANO_REQUIRE_GPU();
  const FrameStack frames = io::loadCameraFile(fixture);
  const RotationLog log = io::loadVicon(viconFile(8)).rotations;
  std::size_t used = 0;
  const double psnr = renderAndScore(frames, log, 0.120, &used);
  EXPECT_EQ(used, frames.count());
  EXPECT_GE(psnr, kMinPsnrDb);
  // The wrong offset must visibly hurt, or the test would not see a clock error at all.
  const double psnr_no_offset = renderAndScore(frames, log, 0.0, &used);
  EXPECT_LT(psnr_no_offset, psnr - 1.0);
  std::printf("fixture PSNR %.2f dB with +0.120 s, %.2f dB with 0 s\n", psnr, psnr_no_offset);
  expectNoValidationMessages();
}

}  // namespace
}  // namespace ukfpano::test
