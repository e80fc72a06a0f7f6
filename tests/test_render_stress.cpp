/// Renderer stress: degenerate inputs and sizes at the device's limits. Frames exactly at the
/// poles and on the +-180 deg seam are in hardOrientations() and covered by every GPU-vs-CPU
/// test in test_render.cpp; this file adds single frames, identical timestamps, 10^4 frames,
/// panoramas wider than one device image, frame memory squeezed to one frame per batch, and
/// allocations the device cannot make.
#include "render_support.hpp"
#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/frame_rotations.hpp"
#include "ukfpano/render/gpu_renderer.hpp"

namespace ukfpano::render {
using sim::proceduralWorld;
namespace {

using test::compareImages;
using test::gpuContext;
using test::hardOrientations;

/// Pixels the one frame covers, per orientation of hardOrientations(0). Measured 5480, 5480,
/// 5568, 21126, 20404, 21126, 8386 (2026-12-15); 2 % below, rounded down to 50 (was 1000 for
/// each).
constexpr std::size_t kSingleFrameMinCovered[] = {5350, 5350, 5450, 20700, 19950, 20700, 8200};
/// Fraction of covered pixels where GPU and CPU agree within one level. Measured 1.0 at every
/// orientation, largest difference 1 level (2026-12-15); the bound allows 1e-5 to differ (was
/// 1e-3).
constexpr double kMinSingleFrameAgreement = 0.99999;

TEST(RenderStress, SingleFrameAtEachHardOrientation) {
  UKFPANO_REQUIRE_GPU();
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = proceduralWorld(512);
  GpuRenderer gpu(*gpuContext());
  const std::vector<glm::mat3> orientations = hardOrientations(0);  // seam, both poles, rolls
  ASSERT_EQ(orientations.size(), std::size(kSingleFrameMinCovered));
  for (std::size_t i = 0; i < orientations.size(); ++i) {
    const glm::mat3& R = orientations[i];
    const FrameStack frames = test::framesOf(cam, world, {R});
    const CompositeJob job = test::jobOf({512, 256}, cam, Blend::kFeather, frames, {R});
    const Rgba8Image g = gpu.render(job, job.fullRegion());
    const Rgba8Image c = renderCpu(job, job.fullRegion());
    EXPECT_GT(c.coveredPixels(), kSingleFrameMinCovered[i]) << "orientation " << i;
    EXPECT_GE(compareImages(g, c).fraction(), kMinSingleFrameAgreement) << "orientation " << i;
  }
  test::expectNoValidationMessages();
}

/// Two frames with the same timestamp both get the rotation at that time, in file order.
TEST(RenderStress, IdenticalTimestampsKeepBothFrames) {
  RotationLog log{{0.0, 1.0, 2.0},
                  {Quat::Identity(), Quat(Eigen::AngleAxisd(1.0, Vec3::UnitZ())),
                   Quat(Eigen::AngleAxisd(2.0, Vec3::UnitZ()))},
                  {true, true, true}};
  const MatchedFrames m = matchFrames({0.5, 1.5, 1.5, 1.9}, log, 0.0, 10.0);
  ASSERT_EQ(m.frame_index.size(), 4u);
  EXPECT_EQ(m.frame_index[1], 1u);
  EXPECT_EQ(m.frame_index[2], 2u);
  EXPECT_EQ(m.R_world_cam[1], m.R_world_cam[2]);
  EXPECT_EQ(m.skipped(), 0u);
}

/// Fraction of covered pixels where GPU and CPU agree within one level. Measured 1.0, largest
/// difference 1 level (2026-12-15); the bound allows 1e-5 to differ (was 1e-3).
constexpr double kMinTenThousandFramesAgreement = 0.99999;

/// 10^4 small frames in 4 batches (accumulator path) against the CPU reference.
TEST(RenderStress, TenThousandFramesInSeveralBatches) {
  UKFPANO_REQUIRE_GPU();
  CameraModel cam = defaultPinhole();
  cam.width = 64;
  cam.height = 48;
  cam.fx = cam.fy = 32.0f / std::tan(glm::radians(30.0f));
  cam.cx = 31.5f;
  cam.cy = 23.5f;
  const Rgba8Image world = proceduralWorld(512);
  const std::vector<glm::mat3> R = hardOrientations(10'000 - 7);
  const FrameStack frames = test::framesOf(cam, world, R);
  const CompositeJob job = test::jobOf({512, 256}, cam, Blend::kFeather, frames, R);
  GpuRenderOptions options;
  options.max_frames_per_batch = 2500;
  GpuRenderer gpu(*gpuContext(), options);
  RenderStats stats;
  const Rgba8Image g = gpu.render(job, job.fullRegion(), &stats);
  EXPECT_EQ(stats.batches, 4);
  const Rgba8Image c = renderCpu(job, job.fullRegion());
  EXPECT_EQ(c.coveredPixels(), std::size_t(512) * 256);
  EXPECT_GE(compareImages(g, c).fraction(), kMinTenThousandFramesAgreement);
  test::expectNoValidationMessages();
}

/// Fraction of covered pixels where GPU and CPU agree within one level, per region. Measured
/// 1.0 in both, largest difference 1 level (2026-12-15, lavapipe: 16384 px limit); the bound
/// allows 1e-5 to differ (was 1e-3).
constexpr double kMinWideRegionAgreement = 0.99999;

/// A panorama wider than the device's largest image renders region by region (as the CLI
/// does), each region exact against the CPU reference of the same region; a region beyond the
/// limit is a contract violation, not a silent wrong image (see the death test).
TEST(RenderStress, PanoramaWiderThanTheDeviceLimitInRegions) {
  UKFPANO_REQUIRE_GPU();
  const int limit = int(gpuContext()->limits().maxImageDimension2D);
  const int width = limit + limit / 4;
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = proceduralWorld(1024);
  const std::vector<glm::mat3> R = hardOrientations(20);
  const FrameStack frames = test::framesOf(cam, world, R);
  const CompositeJob job = test::jobOf({width, width / 2}, cam, Blend::kFeather, frames, R);
  GpuRenderer gpu(*gpuContext());
  // A 64-row strip through the equator, split where one device image ends.
  for (const Region region :
       {Region{0, width / 4 - 32, limit, 64}, Region{limit, width / 4 - 32, width - limit, 64}}) {
    const Rgba8Image g = gpu.render(job, region);
    const Rgba8Image c = renderCpu(job, region);
    EXPECT_GT(c.coveredPixels(), 0u);
    EXPECT_GE(compareImages(g, c).fraction(), kMinWideRegionAgreement);
  }
  test::expectNoValidationMessages();
}

TEST(RenderStressDeathTest, RegionBeyondTheDeviceLimitIsAContractViolation) {
  UKFPANO_REQUIRE_GPU();
  const int too_wide = int(gpuContext()->limits().maxImageDimension2D) + 32;
  FrameStack frames;
  frames.width = 320;
  frames.height = 240;
  CompositeJob job;
  job.pano = {too_wide, 64};
  job.frames = &frames;
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(GpuRenderer(*gpuContext()).render(job, job.fullRegion()), "contract violated");
}

/// Fraction of covered pixels within one level of the single-batch image. Measured 1.0,
/// largest difference 0 (2026-12-15); the bound allows 1e-5 to differ (was 1e-3).
constexpr double kMinOneFramePerBatchAgreement = 0.99999;

/// Frame memory squeezed to one frame per batch: the same image as one batch.
TEST(RenderStress, OneFramePerBatchUnderMemoryPressure) {
  UKFPANO_REQUIRE_GPU();
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = proceduralWorld(512);
  const std::vector<glm::mat3> R = hardOrientations(5);
  const FrameStack frames = test::framesOf(cam, world, R);
  const CompositeJob job = test::jobOf({512, 256}, cam, Blend::kFeather, frames, R);
  GpuRenderOptions squeezed;
  squeezed.frame_budget_bytes = 1;  // less than one frame: batches of one
  RenderStats stats;
  const Rgba8Image a = GpuRenderer(*gpuContext(), squeezed).render(job, job.fullRegion(), &stats);
  const Rgba8Image b = GpuRenderer(*gpuContext()).render(job, job.fullRegion());
  EXPECT_EQ(stats.batches, int(R.size()));
  EXPECT_GE(compareImages(a, b).fraction(), kMinOneFramePerBatchAgreement);
  test::expectNoValidationMessages();
}

/// An allocation the device cannot make is a VulkanError naming the call, not a crash.
TEST(RenderStress, ImpossibleAllocationIsAClearError) {
  UKFPANO_REQUIRE_GPU();
  try {
    gpuContext()->createBuffer(VkDeviceSize(1) << 50, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    ADD_FAILURE() << "a 1 PiB buffer was created";
  } catch (const VulkanError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("vkCreateBuffer") != std::string::npos ||
                what.find("vkAllocateMemory") != std::string::npos)
        << what;
    EXPECT_NE(what.find("VK_ERROR_OUT_OF"), std::string::npos) << what;
    std::printf("1 PiB buffer: %s\n", what.c_str());
  }
  // The validation layer may warn about the request itself: that is what this test asks for.
  test::takeValidationMessages();
}

}  // namespace
}  // namespace ukfpano::render
