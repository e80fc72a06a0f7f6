// Renderer: geometry properties, conservative binning, and GPU output against the CPU
// reference of the same math (sizes, projections, camera models, blend modes, batches).
#include <cmath>

#include "render_support.hpp"
#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/detail/binning.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/render/panorama.hpp"

namespace ukfpano::test {
namespace {

using namespace ukfpano::render;
using namespace ukfpano::sim;

/// Float geometry, largest round-trip error (pixels): panorama pixel -> direction -> pixel on
/// 4096 x 2048 measured 0.0071 (2026-12-15), 13 % margin (was 0.016); camera pixel -> ray ->
/// pixel measured 7.6e-6 (one float ulp at 100 px), the bound about three ulps at the frame's
/// far edge (was 2e-3).
constexpr float kEquirectRoundTripPx = 0.008f;
constexpr float kCameraRoundTripPx = 1e-4f;

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

TEST(Geometry, EquirectRoundTripsAndStaysFiniteAtPolesAndSeam) {
  PanoramaSpec pano{4096, 2048};
  for (int row : {0, 1, 1023, 2046, 2047})
    for (int col : {0, 1, 2047, 4094, 4095}) {
      const glm::vec3 d = panoramaDirection(pano, float(col), float(row));
      ASSERT_TRUE(finite(d));
      EXPECT_NEAR(glm::length(d), 1.0f, 1e-6f);
      const glm::vec2 p = equirectPixel(d, pano.width, pano.height);
      // At the seam the column may come back one panorama width away.
      const float dc = std::fmod(std::abs(p.x - float(col)) + 1.0f, float(pano.width)) - 1.0f;
      EXPECT_NEAR(dc, 0.0f, kEquirectRoundTripPx) << col << "," << row;
      EXPECT_NEAR(p.y, float(row), kEquirectRoundTripPx) << col << "," << row;
    }
}

TEST(Geometry, ConventionCentreColumnIsWorldXAndTopIsUp) {
  PanoramaSpec pano{400, 200};
  const glm::vec2 x = equirectPixel({1, 0, 0}, 400, 200);
  EXPECT_NEAR(x.x, 199.5f, 1e-4f);
  EXPECT_NEAR(x.y, 99.5f, 1e-4f);
  EXPECT_LT(equirectPixel({0, 1, 0}, 400, 200).x, 199.5f);  // +y lies left of centre
  EXPECT_GT(panoramaDirection(pano, 10, 0).z, 0.99f);
}

TEST(Geometry, CylindricalClampsLatitude) {
  PanoramaSpec pano{1000, naturalHeight(Projection::kCylindrical, 1000, glm::radians(75.0f)),
                    Projection::kCylindrical};
  const glm::vec3 top = panoramaDirection(pano, 0, 0);
  ASSERT_TRUE(finite(top));
  EXPECT_LE(std::asin(top.z), glm::radians(75.0f));
  EXPECT_GT(std::asin(top.z), glm::radians(74.5f));
}

TEST(Geometry, CameraModelsRoundTripIncludingCorners) {
  for (const CameraModel& cam : {defaultPinhole(), defaultEquiangular()})
    for (float u : {-0.5f, 0.0f, 100.25f, 319.5f})
      for (float v : {-0.5f, 119.5f, 239.5f}) {
        const auto uv = projectToCamera(cam, cameraRay(cam, u, v));
        ASSERT_TRUE(uv.has_value());
        EXPECT_NEAR(uv->x, u, kCameraRoundTripPx) << toString(cam.kind);
        EXPECT_NEAR(uv->y, v, kCameraRoundTripPx) << toString(cam.kind);
      }
}

TEST(Geometry, PinholeFollowsTheDataReadme) {
  const CameraModel cam = defaultPinhole();
  // Optical axis body +x, image left body +y, image up body +z.
  EXPECT_NEAR(projectToCamera(cam, {1, 0, 0})->x, 159.5f, 1e-4f);
  EXPECT_LT(projectToCamera(cam, glm::normalize(glm::vec3(1, 0.1f, 0)))->x, 159.5f);
  EXPECT_LT(projectToCamera(cam, glm::normalize(glm::vec3(1, 0, 0.1f)))->y, 119.5f);
  EXPECT_FALSE(projectToCamera(cam, {-1, 0, 0}).has_value());
  EXPECT_FALSE(projectToCamera(cam, {0, 1, 0}).has_value());
}

TEST(Binning, ListsEveryFrameThatCoversAPixel) {
  const Rgba8Image world = proceduralWorld(256);
  for (const CameraModel& cam : {defaultPinhole(), defaultEquiangular()})
    for (Projection proj : {Projection::kEquirect, Projection::kCylindrical}) {
      const auto R = hardOrientations(20);
      const FrameStack frames = framesOf(cam, world, R);
      const CompositeJob job = jobOf({360, naturalHeight(proj, 360, glm::radians(75.0f)), proj},
                                     cam, Blend::kFeather, frames, R);
      const TileBins bins = binFrames(job, job.fullRegion());
      std::size_t covered = 0, listed = 0, missed = 0;
      for (int y = 0; y < job.pano.height; ++y)
        for (int x = 0; x < job.pano.width; ++x) {
          const std::size_t t = std::size_t(y / kTileHeight) * bins.tiles_x + x / kTileWidth;
          const glm::vec3 d = panoramaDirection(job.pano, float(x), float(y));
          for (std::uint32_t k = 0; k < R.size(); ++k) {
            const auto uv = projectToCamera(cam, glm::transpose(R[k]) * d);
            if (!uv || !insideFrame(cam, *uv)) continue;
            ++covered;
            const auto* b = bins.entries.data() + bins.offsets[t];
            const auto* e = bins.entries.data() + bins.offsets[t + 1];
            if (std::find(b, e, k) == e) ++missed;
          }
        }
      for (std::size_t t = 0; t < bins.tileCount(); ++t)
        listed += bins.offsets[t + 1] - bins.offsets[t];
      EXPECT_GT(covered, 0u);
      EXPECT_EQ(missed, 0u) << toString(cam.kind) << " " << toString(proj);
      EXPECT_GT(listed, 0u);
    }
}

struct Case {
  int width;
  Projection projection;
  CameraKind camera;
  Blend blend;
  int frames;
  double min_coverage;  ///< covered pixels / panorama pixels, lower bound
};

std::string name(const Case& c) {
  return std::to_string(c.width) + "_" + toString(c.projection) + "_" + toString(c.camera) + "_" +
         toString(c.blend) + "_" + std::to_string(c.frames);
}

/// Fraction of covered pixels where GPU and CPU agree within one level. Measured 1.0 in five
/// cases and 0.9999986 (one pixel) in 900_cylindrical_equiangular_latest_16 (2026-12-15); the
/// bound allows 1e-5 of the covered pixels to differ (was 1e-3).
constexpr double kMinGpuCpuAgreement = 0.99999;

class GpuMatchesCpu : public ::testing::TestWithParam<Case> {};

TEST_P(GpuMatchesCpu, OnNearlyEveryCoveredPixel) {
  UKFPANO_REQUIRE_GPU();
  const Case c = GetParam();
  const CameraModel cam =
      c.camera == CameraKind::kPinhole ? defaultPinhole() : defaultEquiangular();
  const Rgba8Image world = proceduralWorld(1024);
  const auto R = hardOrientations(c.frames - 7);
  const FrameStack frames = framesOf(cam, world, R);
  const CompositeJob job =
      jobOf({c.width, naturalHeight(c.projection, c.width, glm::radians(75.0f)), c.projection}, cam,
            c.blend, frames, R);
  GpuRenderer gpu(*gpuContext());
  const Rgba8Image g = gpu.render(job, job.fullRegion());
  const Rgba8Image r = renderCpu(job, job.fullRegion());
  const ImageAgreement a = compareImages(g, r);
  EXPECT_GT(double(a.covered), c.min_coverage * double(job.pano.width) * job.pano.height);
  EXPECT_GE(a.fraction(), kMinGpuCpuAgreement) << "max difference " << a.max_diff << " levels";
  expectNoValidationMessages();
}

// Coverage bounds 2-3 % below the measured coverage (2026-12-15, in order: 0.735, 0.832, 0.586,
// 0.792, 0.757, 0.915; the bound was 1/20 for every case).
INSTANTIATE_TEST_SUITE_P(
    Renderer, GpuMatchesCpu,
    ::testing::Values(
        Case{512, Projection::kEquirect, CameraKind::kPinhole, Blend::kFeather, 20, 0.72},
        Case{1024, Projection::kEquirect, CameraKind::kPinhole, Blend::kLatest, 30, 0.81},
        Case{777, Projection::kEquirect, CameraKind::kEquiangular, Blend::kFeather, 12, 0.57},
        Case{640, Projection::kCylindrical, CameraKind::kPinhole, Blend::kFeather, 20, 0.77},
        Case{900, Projection::kCylindrical, CameraKind::kEquiangular, Blend::kLatest, 16, 0.74},
        Case{2048, Projection::kEquirect, CameraKind::kPinhole, Blend::kFeather, 40, 0.89}),
    [](const auto& info) { return name(info.param); });

/// Batched against whole, and a region against the same crop of the whole: fraction of covered
/// pixels within one level. Measured 1.0 for both blends, largest difference 0 (2026-12-15);
/// the bound allows 1e-5 of the covered pixels to differ (was 1e-3).
constexpr double kMinBatchedAgreement = 0.99999;

TEST(GpuRenderer, BatchesAndRegionsGiveTheSameImage) {
  UKFPANO_REQUIRE_GPU();
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = proceduralWorld(512);
  const auto R = hardOrientations(13);
  const FrameStack frames = framesOf(cam, world, R);
  for (Blend blend : {Blend::kFeather, Blend::kLatest}) {
    const CompositeJob job = jobOf({600, 300}, cam, blend, frames, R);
    GpuRenderer whole(*gpuContext());
    // Batches of 3 frames, and dispatches in pieces for progress reports.
    std::size_t calls = 0, last_done = 0, last_total = 0;
    GpuRenderOptions options;
    options.max_frames_per_batch = 3;
    options.progress = [&](std::size_t done, std::size_t total) {
      ++calls;
      EXPECT_GT(done, last_done);
      last_done = done;
      last_total = total;
    };
    GpuRenderer batched(*gpuContext(), options);
    RenderStats stats;
    const Rgba8Image a = whole.render(job, job.fullRegion());
    const Rgba8Image b = batched.render(job, job.fullRegion(), &stats);
    EXPECT_EQ(stats.batches, 7);
    EXPECT_GT(calls, 7u);
    EXPECT_EQ(last_done, last_total);
    EXPECT_GE(compareImages(a, b).fraction(), kMinBatchedAgreement) << toString(blend);
    // A region equals the same rectangle of the whole panorama.
    const Region region{100, 37, 333, 200};
    const Rgba8Image part = whole.render(job, region);
    Rgba8Image crop(region.width, region.height);
    for (int y = 0; y < region.height; ++y)
      std::copy_n(a.at(region.x, region.y + y), region.width * 4, crop.at(0, y));
    EXPECT_GE(compareImages(part, crop).fraction(), kMinBatchedAgreement);
  }
  expectNoValidationMessages();
}

TEST(GpuRenderer, NoFramesGivesAnEmptyPanorama) {
  UKFPANO_REQUIRE_GPU();
  FrameStack frames;
  frames.width = 320;
  frames.height = 240;
  CompositeJob job;
  job.pano = {64, 32};
  job.frames = &frames;
  GpuRenderer gpu(*gpuContext());
  const Rgba8Image img = gpu.render(job, job.fullRegion());
  EXPECT_TRUE(std::all_of(img.pixels.begin(), img.pixels.end(), [](auto v) { return v == 0; }));
  expectNoValidationMessages();
}

/// Tiles the first frame (at the horizon) touches, as a fraction of all. Measured 16 of 200
/// (0.08) for both blends (2026-12-15); 12.5 % margin (was 1/4).
constexpr double kMaxHorizonFrameTileFraction = 0.09;
/// Streamed against batch, feather blend: fraction of covered pixels within one level. Measured
/// 1.0, largest difference 0 (2026-12-15); the bound allows 1e-5 to differ (was 1e-3).
constexpr double kMinStreamedAgreement = 0.99999;

TEST(Panorama, StreamingEqualsBatchAndTouchesOnlyTheFootprint) {
  UKFPANO_REQUIRE_GPU();
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = proceduralWorld(512);
  const auto R = hardOrientations(9);  // includes the seam and both poles
  const FrameStack frames = framesOf(cam, world, R);
  for (Blend blend : {Blend::kLatest, Blend::kFeather}) {
    const CompositeJob job = jobOf({640, 320}, cam, blend, frames, R);
    const Rgba8Image batch = GpuRenderer(*gpuContext()).render(job, job.fullRegion());
    Panorama pano(*gpuContext(), job.pano, cam, blend);
    const std::size_t tiles =
        std::size_t((640 + kTileWidth - 1) / kTileWidth) * ((320 + kTileHeight - 1) / kTileHeight);
    for (std::uint32_t k = 0; k < R.size(); ++k) {
      pano.addFrame(frames.frame(k), R[k]);
      if (k == 0) {
        EXPECT_LE(double(pano.lastTilesTouched()), kMaxHorizonFrameTileFraction * double(tiles));
      }
    }
    EXPECT_EQ(pano.frameCount(), R.size());
    const Rgba8Image streamed = pano.snapshot();
    if (blend == Blend::kLatest) {
      EXPECT_EQ(streamed.pixels, batch.pixels);
    } else {
      EXPECT_GE(compareImages(streamed, batch).fraction(), kMinStreamedAgreement);
    }
  }
  expectNoValidationMessages();
}

/// Fraction of synthesised channel values where GPU and CPU agree within one level. Measured
/// 0.998827 (pinhole) and 0.998825 (equiangular) (2026-12-15); the bound allows 11 % more
/// disagreeing values (1.3e-3 against 1.17e-3; was 0.998).
constexpr double kMinSynthAgreement = 0.9987;

TEST(Synth, GpuMatchesCpu) {
  UKFPANO_REQUIRE_GPU();
  const Rgba8Image world = proceduralWorld(1024);
  for (const CameraModel& cam : {defaultPinhole(), defaultEquiangular()}) {
    SynthJob s;
    s.camera = cam;
    s.world = &world;
    s.R_world_cam = hardOrientations(3);
    for (std::size_t i = 0; i < s.R_world_cam.size(); ++i) s.ts.push_back(double(i));
    s.supersample = 2;
    GpuSynthesizer gpu(*gpuContext());
    const FrameStack g = gpu.render(s);
    const FrameStack c = synthesizeCpu(s);
    ASSERT_EQ(g.rgba.size(), c.rgba.size());
    std::size_t close = 0;
    for (std::size_t i = 0; i < g.rgba.size(); ++i)
      close += std::abs(int(g.rgba[i]) - int(c.rgba[i])) <= 1;
    // Looser than the renderer's agreement: the synth samples the world at every ray with the
    // GPU's polynomial asin/atan, and the procedural world has hard edges (checker, landmarks)
    // where a shift of a hundredth of a pixel changes a level.
    EXPECT_GE(double(close) / double(g.rgba.size()), kMinSynthAgreement) << toString(cam.kind);
  }
  expectNoValidationMessages();
}

}  // namespace
}  // namespace ukfpano::test
