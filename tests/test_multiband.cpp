// Multi-band blending (render/multiband.hpp): the band rule, the CPU reference's collapse of
// one frame, the +-180 deg seam, an exposure step, and the GPU against the CPU reference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "render_support.hpp"
#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/render/multiband.hpp"
#include "ukfpano/render/stitch.hpp"
#include "ukfpano/sim/synth.hpp"

namespace ukfpano {
namespace {

using namespace render;  // NOLINT(google-build-using-namespace)

constexpr float kDeg = 3.14159265f / 180.0f;

const Rgba8Image& world() {
  static const Rgba8Image w = sim::proceduralWorld(1024);
  return w;
}

TEST(MultibandBands, CountFollowsTheFrameSize) {
  EXPECT_EQ(bandCount(320, 240), 5);  // coarsest frame level 20 x 15
  EXPECT_EQ(bandCount(640, 480), 6);
  EXPECT_EQ(bandCount(4000, 3000), kMaxBands);
  EXPECT_EQ(bandCount(16, 64), 2);
  EXPECT_EQ(bandCount(7, 7), 1);
  const BandLayout l = bandLayout(defaultPinhole(), 3);
  EXPECT_EQ(l.size[4], glm::ivec2(20, 15));
  // About 4/3 of the frame: 320 x 240 + 160 x 120 + 80 x 60 + 40 x 30 + 20 x 15.
  EXPECT_EQ(l.frame_texels, 76800u + 19200u + 4800u + 1200u + 300u);
  EXPECT_EQ(l.texel(1, 2), 3 * 76800u + 2 * 19200u);
}

// One frame alone: the bands are differences of the frame's own resampled levels, so the
// collapse telescopes to level 0, the feather render of that frame; only float rounding of
// the coarse levels' two weighted means (equal for one frame) is left.
TEST(Multiband, OneFrameReproducesItsFeatherRender) {
  const CameraModel cam = defaultPinhole();
  for (const glm::mat3& R : {test::rotationFromYawPitchRoll(30 * kDeg, 10 * kDeg, 0),
                             test::rotationFromYawPitchRoll(-120 * kDeg, -60 * kDeg, 40 * kDeg)}) {
    const FrameStack frames = test::framesOf(cam, world(), {R});
    const PanoramaSpec pano{2048, 1024};
    const Rgba8Image feather =
        renderCpu(test::jobOf(pano, cam, Blend::kFeather, frames, {R}), {0, 0, 2048, 1024});
    const Rgba8Image multi =
        renderCpu(test::jobOf(pano, cam, Blend::kMultiband, frames, {R}), {0, 0, 2048, 1024});
    EXPECT_EQ(multi.coveredPixels(), feather.coveredPixels());
    const double psnr = test::psnrCovered(multi, feather);
    std::printf("one frame: multiband against feather %.2f dB\n", psnr);
    // Measured 2026-12-22: identical, and 106.2 dB (a handful of pixels one level apart). With
    // the Laplacian taken in frame space, before the resampling, until that day: 41.1 and
    // 42.3 dB.
    constexpr double kMinOneFramePsnrDb = 90.0;
    EXPECT_GT(psnr, kMinOneFramePsnrDb);
  }
}

// A frame straddling the +-180 deg seam renders as the same frame turned by 180 deg of yaw,
// shifted by half the panorama: every level wraps, so no column differs near the seam.
TEST(Multiband, SeamAtPlusMinus180DegreesDoesNotShow) {
  const CameraModel cam = defaultPinhole();
  const glm::mat3 R0 = test::rotationFromYawPitchRoll(2 * kDeg, 5 * kDeg, 10 * kDeg);
  const glm::mat3 R180 = test::rotationFromYawPitchRoll(182 * kDeg, 5 * kDeg, 10 * kDeg);
  const glm::mat3 Rn = test::rotationFromYawPitchRoll(-25 * kDeg, -20 * kDeg, 0);
  const glm::mat3 Rn180 = test::rotationFromYawPitchRoll(155 * kDeg, -20 * kDeg, 0);
  const FrameStack frames = test::framesOf(cam, world(), {R0, Rn});
  constexpr int kW = 512, kH = 256;
  const Rgba8Image centre =
      renderCpu(test::jobOf({kW, kH}, cam, Blend::kMultiband, frames, {R0, Rn}), {0, 0, kW, kH});
  const Rgba8Image seam = renderCpu(
      test::jobOf({kW, kH}, cam, Blend::kMultiband, frames, {R180, Rn180}), {0, 0, kW, kH});
  Rgba8Image shifted(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) std::copy_n(seam.at((x + kW / 2) % kW, y), 4, shifted.at(x, y));
  const test::ImageAgreement a = test::compareImages(shifted, centre);
  ASSERT_GT(a.covered, 0u);
  // The seam runs through the frame: both edges of the panorama are covered.
  EXPECT_NE(seam.at(0, kH / 2)[3], 0);
  EXPECT_NE(seam.at(kW - 1, kH / 2)[3], 0);
  std::printf("seam: %.6f within one level, max difference %d\n", a.fraction(), a.max_diff);
  // Only direction rounding differs (the two renders' rays differ in the last bits).
  constexpr double kMinSeamAgreement = 0.999;
  constexpr int kMaxSeamDifference = 2;
  EXPECT_GE(a.fraction(), kMinSeamAgreement);
  EXPECT_LE(a.max_diff, kMaxSeamDifference);
}

// Frames whose exposures differ (gains 0.7 to 1.4, no compensation): against the panorama of
// the same frames at one exposure, multi-band blending spreads each exposure step over a
// wider transition in the coarse bands than feather and is closer (measured 2026-12-22:
// 22.50 dB against feather's 21.24).
TEST(Multiband, RemovesAnExposureStepBetterThanFeather) {
  const CameraModel cam = defaultPinhole();
  std::vector<glm::mat3> R;
  for (int i = 0; i < 4; ++i)
    R.push_back(test::rotationFromYawPitchRoll(float(25 * i) * kDeg, float(6 * (i % 2)) * kDeg, 0));
  const FrameStack clean = test::framesOf(cam, world(), R);
  FrameStack stepped = clean;
  const PhotometricModel model{
      .gains = {glm::vec3(1.0f), glm::vec3(1.4f), glm::vec3(0.7f), glm::vec3(1.2f)},
      .vignetting = {}};
  sim::applyPhotometric(stepped, cam, model, 1);
  const PanoramaSpec pano{1024, 512};
  const Region all{0, 0, 1024, 512};
  const Rgba8Image reference = renderCpu(test::jobOf(pano, cam, Blend::kFeather, clean, R), all);
  const double feather = test::psnrGainFitted(
      renderCpu(test::jobOf(pano, cam, Blend::kFeather, stepped, R), all), reference);
  const double multi = test::psnrGainFitted(
      renderCpu(test::jobOf(pano, cam, Blend::kMultiband, stepped, R), all), reference);
  std::printf("exposure steps against one exposure: feather %.2f dB, multiband %.2f dB\n", feather,
              multi);
  EXPECT_GT(multi, feather);
}

// The GPU composite (kBlend 2) and collapse against the CPU reference of the same math, from
// the same quantised pyramids: one batch, batches of 3 frames, and staged uploads in batches
// of 4 (the last one of 2: each level's slots are copied, not the buffer's first bytes), with
// and without exposure compensation, the +-180 deg seam and both poles among the orientations.
TEST(MultibandGpu, MatchesTheCpuReference) {
  UKFPANO_REQUIRE_GPU();
  const CameraModel cam = defaultPinhole();
  const auto R = test::hardOrientations(6);
  const FrameStack frames = test::framesOf(cam, world(), R);
  GpuRenderer gpu(*test::gpuContext());
  GpuRenderer gpu3(*test::gpuContext(), GpuRenderOptions{.max_frames_per_batch = 3});
  GpuRenderer staged(*test::gpuContext(),
                     GpuRenderOptions{.upload = FrameUpload::kStaged, .max_frames_per_batch = 4});
  for (const bool compensate : {false, true}) {
    CompositeJob job = test::jobOf({1024, 512}, cam, Blend::kMultiband, frames, R);
    if (compensate) {
      PhotometricModel model{.gains = {}, .vignetting = {-0.3f, 0.05f, 0.0f}};
      for (std::size_t k = 0; k < R.size(); ++k) model.gains.emplace_back(0.7f + 0.05f * float(k));
      setPhotometric(job, model);
    }
    const Rgba8Image c = renderCpu(job, job.fullRegion());
    for (GpuRenderer* g : {&gpu, &gpu3, &staged}) {
      const test::ImageAgreement a = test::compareImages(g->render(job, job.fullRegion()), c);
      std::printf("compensate %d, %s: agreement %.7f, max difference %d levels\n", compensate,
                  g == &gpu    ? "one batch"
                  : g == &gpu3 ? "batches of 3"
                               : "staged, batches of 4",
                  a.fraction(), a.max_diff);
      EXPECT_GT(a.covered, 0u);
      // The renderer's bound (test_render.cpp kMinGpuCpuAgreement).
      constexpr double kMinMultibandAgreement = 0.99999;
      EXPECT_GE(a.fraction(), kMinMultibandAgreement) << "max difference " << a.max_diff;
    }
  }
  test::expectNoValidationMessages();
}

}  // namespace
}  // namespace ukfpano
