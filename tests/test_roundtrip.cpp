// Must-show round trips on the real world photo: synth -> render with the same rotations, and
// the shared fixture (rendered independently of this project) with its known clock offset.
#include "lens_support.hpp"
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

/// PSNR of the stitched panorama against the world photo (the acceptance level was
/// 35 dB), synthesised here from set 8 at 2 Hz. Measured 35.64 dB (2026-12-15); 0.44 dB
/// margin (11 % more squared error).
constexpr double kSynthRoundTripMinPsnrDb = 35.2;
/// The same for the shared fixture at its +0.120 s. Measured 35.20 dB (2026-12-15); the bound,
/// the 35 dB unchanged, sits 0.2 dB (5 % more squared error) below it.
constexpr double kFixtureMinPsnrDb = 35.0;
/// How much worse the fixture stitches with the clock offset left out (dB). Measured 16.15 dB
/// (35.20 - 19.05, 2026-12-15); 13 % margin (was 1 dB).
constexpr double kMinClockErrorPenaltyDb = 14.0;

std::filesystem::path worldFile() { return dataDir() / "worlds/jordan_pond_4096x2048.jpg"; }

/// What `ukfpano render` does: default prefilter, feather blend, 2048 x 1024 equirect; PSNR
/// against the world resized by area averaging, over covered pixels.
double renderAndScore(FrameStack frames, const CameraModel& camera, const RotationLog& log,
                      double offset_s, std::size_t* used) {
  sharpenFrames(frames, kDefaultSharpen);
  const StitchPlan plan =
      planStitch(frames, camera, log, {.pano = {2048, 1024}, .time_offset_s = offset_s});
  *used = plan.job.size();
  GpuRenderer gpu(*gpuContext());
  const Rgba8Image pano = stitch(gpu, plan.job);
  const Rgba8Image world = media::resizeArea(media::readImage(worldFile()), 2048, 1024);
  return media::psnrWhereCovered(pano, world, pano);
}

/// The same bound for every camera model: the pinhole, the 480 x 360 fisheye and the 320 x 240
/// barrel radial-tangential lens, both at f = 340 px, so that their frames resolve at least the
/// panorama's 326 px/rad where their feather weight is high (the pinhole resolves 277 px/rad at
/// its centre, 312 on average over its frame). Measured 35.64 (pinhole), 37.21 (fisheye) and
/// 37.37 dB (radtan) (2026-12-15). At the pinhole's f = 277 px (fisheye 640 x 480) and f = 260
/// px (radtan) they measured 33.97 and 33.67 dB: the fisheye mostly because it covers twice the
/// panorama (35.49 dB over the pinhole's pixels), the radtan lens because it resolves 261 px/rad
/// against the pinhole's 300 (docs/rendering.md, the round-trip table).
class SynthRoundTrip : public ::testing::TestWithParam<CameraKind> {};

TEST_P(SynthRoundTrip, ThenRenderMatchesTheWorld) {
  UKFPANO_REQUIRE_DATA(worldFile());
  UKFPANO_REQUIRE_DATA(viconFile(8));
  UKFPANO_REQUIRE_GPU();
  const CameraModel camera = GetParam() == CameraKind::kFisheye  ? test::sharpFisheye()
                             : GetParam() == CameraKind::kRadTan ? test::barrelRadTan(340.0f)
                                                                 : defaultPinhole();
  const RotationLog log = io::loadVicon(viconFile(8)).rotations;
  const Rgba8Image world = media::readImage(worldFile());
  SynthJob s;
  s.camera = camera;
  s.world = &world;
  addFramesAlong(s, log, 2.0, 0.0);
  GpuSynthesizer synth(*gpuContext());
  const FrameStack frames = synth.render(s);
  std::size_t used = 0;
  const double psnr = renderAndScore(frames, camera, log, 0.0, &used);
  EXPECT_EQ(used, frames.count());
  EXPECT_GE(psnr, kSynthRoundTripMinPsnrDb);
  std::printf("synth -> render PSNR %.2f dB over %zu frames (%s %d x %d)\n", psnr, used,
              toString(camera.kind), camera.width, camera.height);
  expectNoValidationMessages();
}

INSTANTIATE_TEST_SUITE_P(RoundTrip, SynthRoundTrip,
                         ::testing::Values(CameraKind::kPinhole, CameraKind::kFisheye,
                                           CameraKind::kRadTan),
                         [](const auto& info) { return std::string(toString(info.param)); });

TEST(RoundTrip, SharedFixtureWithItsClockOffsetMatchesTheWorld) {
  const auto fixture = dataDir() / "synthetic/cam8_jordan_pond_1hz.mat";
  UKFPANO_REQUIRE_DATA(fixture);
  UKFPANO_REQUIRE_DATA(worldFile());
  UKFPANO_REQUIRE_GPU();
  const FrameStack frames = io::loadCameraFile(fixture);
  const RotationLog log = io::loadVicon(viconFile(8)).rotations;
  std::size_t used = 0;
  const double psnr = renderAndScore(frames, defaultPinhole(), log, 0.120, &used);
  EXPECT_EQ(used, frames.count());
  EXPECT_GE(psnr, kFixtureMinPsnrDb);
  // The wrong offset must visibly hurt, or the test would not see a clock error at all.
  const double psnr_no_offset = renderAndScore(frames, defaultPinhole(), log, 0.0, &used);
  EXPECT_LT(psnr_no_offset, psnr - kMinClockErrorPenaltyDb);
  std::printf("fixture PSNR %.2f dB with +0.120 s, %.2f dB with 0 s\n", psnr, psnr_no_offset);
  expectNoValidationMessages();
}

}  // namespace
}  // namespace ukfpano::test
