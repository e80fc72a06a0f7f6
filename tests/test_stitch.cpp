// The stitching facade (render/stitch.hpp) and the Renderer interface, on the CPU reference:
// planning from a rotation log with a clock offset, whole images, and banded output that is
// the same image as one go.
#include <gtest/gtest.h>

#include "render_support.hpp"
#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/stitch.hpp"
#include "ukfpano/sim/procedural_world.hpp"

namespace ukfpano::render {
namespace {

/// A yaw turn at 1 rad/s over [10, 16] s with a 2 s tracking gap at [12.5, 14.5] s.
RotationLog turnWithGap() {
  RotationLog log;
  for (int i = 0; i <= 600; ++i) {
    const double t = 10.0 + 0.01 * i;
    log.t.push_back(t);
    log.q_world_body.push_back(Quat(Eigen::AngleAxisd(t - 10.0, Vec3::UnitZ())));
    log.valid.push_back(t < 12.5 || t > 14.5);
  }
  return log;
}

/// Frames stamped on a camera clock 0.2 s ahead: ts = t_capture + 0.2.
FrameStack framesStamped(const std::vector<double>& ts) {
  const Rgba8Image world = sim::proceduralWorld(512);
  std::vector<glm::mat3> R(ts.size(), glm::mat3(1.0f));
  FrameStack f = test::framesOf(defaultPinhole(), world, R);
  f.ts = ts;
  return f;
}

TEST(Stitch, PlanMatchesFramesAtTsMinusTheOffset) {
  const RotationLog log = turnWithGap();
  // Captured at 9.5 (before the log), 11, 13 (in the gap), 15.5, 16.5 (after).
  const FrameStack frames = framesStamped({9.7, 11.2, 13.2, 15.7, 16.7});
  const StitchPlan plan =
      planStitch(frames, defaultPinhole(), log, {.pano = {256, 128}, .time_offset_s = 0.2});
  ASSERT_EQ(plan.job.size(), 2u);
  EXPECT_EQ(plan.job.frame_index, (std::vector<std::uint32_t>{1, 3}));
  EXPECT_EQ(plan.matched.outside_range, 2u);
  EXPECT_EQ(plan.matched.in_gap, 1u);
  // Frame 1 was captured at 11.0 s: 1 rad of yaw.
  const glm::vec3 optical_axis = plan.job.R_world_cam[0] * glm::vec3(1, 0, 0);
  EXPECT_NEAR(std::atan2(optical_axis.y, optical_axis.x), 1.0, 1e-5);
  EXPECT_EQ(plan.job.frames, &frames);
  EXPECT_EQ(plan.job.pano.width, 256);
}

/// Collects what a stitch writes.
struct Collect final : RowSink {
  std::vector<Rgba8Image> parts;
  void write(const Rgba8Image& rows) override { parts.push_back(rows); }
};

TEST(Stitch, BandsAndRegionsGiveTheImageOfOneGo) {
  const Rgba8Image world = sim::proceduralWorld(512);
  const std::vector<glm::mat3> R = test::hardOrientations(6);
  const FrameStack frames = test::framesOf(defaultPinhole(), world, R);
  const CompositeJob job = test::jobOf({300, 150}, defaultPinhole(), Blend::kFeather, frames, R);
  CpuRenderer cpu(2);
  EXPECT_NE(cpu.description().find("CPU reference"), std::string::npos);
  EXPECT_EQ(cpu.context(), nullptr);
  const Rgba8Image whole = stitch(cpu, job);

  Collect one;
  const double covered_one = stitchInto(cpu, job, one, {});
  ASSERT_EQ(one.parts.size(), 1u);
  EXPECT_EQ(one.parts[0].pixels, whole.pixels);

  Collect banded;
  std::vector<int> band_rows;
  const double covered_banded =
      stitchInto(cpu, job, banded, {.rows = 40, .region_width = 64, .force = true}, nullptr,
                 [&](int band, int bands, int y0, int height) {
                   EXPECT_EQ(bands, 4);
                   EXPECT_EQ(y0, 40 * band);
                   band_rows.push_back(height);
                 });
  EXPECT_EQ(band_rows, (std::vector<int>{40, 40, 40, 30}));
  ASSERT_EQ(banded.parts.size(), 4u);
  std::vector<std::uint8_t> joined;
  for (const Rgba8Image& b : banded.parts) {
    EXPECT_EQ(b.width, 300);
    joined.insert(joined.end(), b.pixels.begin(), b.pixels.end());
  }
  EXPECT_EQ(joined, whole.pixels);
  EXPECT_EQ(covered_banded, covered_one);
  EXPECT_DOUBLE_EQ(covered_one, double(whole.coveredPixels()) / (300.0 * 150.0));
  EXPECT_GT(covered_one, 0.0);
}

TEST(Stitch, OneCallFromFramesAndRotationsEqualsPlanThenStitch) {
  const RotationLog log = turnWithGap();
  const FrameStack frames = framesStamped({10.5, 11.2, 11.9, 15.0, 15.7});
  const StitchOptions options{.pano = {256, 128}, .time_offset_s = 0.2};
  CpuRenderer cpu;
  const Rgba8Image planned = stitch(cpu, planStitch(frames, defaultPinhole(), log, options).job);
  const Rgba8Image direct = stitch(cpu, frames, defaultPinhole(), log, options);
  EXPECT_GT(direct.coveredPixels(), 0u);
  EXPECT_EQ(direct.pixels, planned.pixels);
  Collect sink;
  const double covered =
      stitchInto(cpu, frames, defaultPinhole(), log, options, sink, {.rows = 50, .force = true});
  ASSERT_EQ(sink.parts.size(), 3u);
  EXPECT_DOUBLE_EQ(covered, double(planned.coveredPixels()) / (256.0 * 128.0));
}

TEST(Stitch, SphereCoverageWeighsRowsByTheSolidAngleTheyCover) {
  Rgba8Image pano(64, 32);
  EXPECT_EQ(sphereCoverage(pano), 0.0);
  for (int y = 0; y < 16; ++y)  // the northern hemisphere
    for (int x = 0; x < 64; ++x) pano.at(x, y)[3] = 255;
  EXPECT_NEAR(sphereCoverage(pano), 0.5, 1e-12);
  Rgba8Image cap(64, 32);  // the top row alone: a thin polar cap, far less than 1/32
  for (int x = 0; x < 64; ++x) cap.at(x, 0)[3] = 255;
  EXPECT_LT(sphereCoverage(cap), 0.5 / 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) cap.at(x, y)[3] = 1;
  EXPECT_NEAR(sphereCoverage(cap), 1.0, 1e-12);
}

}  // namespace
}  // namespace ukfpano::render
