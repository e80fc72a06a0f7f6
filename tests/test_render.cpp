// Renderer: geometry properties, conservative binning, and GPU output against the CPU
// reference of the same math (sizes, projections, camera models, blend modes, batches).
#include <cmath>
#include <numbers>

#include "lens_support.hpp"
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

/// Even rounding of 2 pi fx moves the width by at most 1 px of about 1700: relative 1e-3.
constexpr double kNativeWidthRelative = 1e-3;

TEST(Geometry, NativePanoramaWidthSpansOneFramePixelPerPanoramaPixel) {
  // The equiangular camera sees 60 deg over 320 px: six frame widths round the equator.
  EXPECT_EQ(nativePanoramaWidth(defaultEquiangular()), 1920);
  EXPECT_EQ(nativePanoramaWidth(defaultPinhole()), 1742);  // 2 pi 277.128 = 1741.2
  for (const CameraModel& cam : {defaultPinhole(), defaultEquiangular(), test::wideFisheye(),
                                 test::sharpFisheye(), test::barrelRadTan()}) {
    const int w = nativePanoramaWidth(cam);
    EXPECT_EQ(w % 2, 0) << toString(cam.kind);
    // One pixel step on the optical axis against one panorama pixel at the equator.
    const glm::vec3 a = cameraRay(cam, cam.cx, cam.cy), b = cameraRay(cam, cam.cx + 1.0f, cam.cy);
    const double frame_px_rad =
        std::atan2(double(glm::length(glm::cross(a, b))), double(glm::dot(a, b)));
    EXPECT_NEAR(frame_px_rad * w / (2.0 * std::numbers::pi), 1.0, kNativeWidthRelative)
        << toString(cam.kind);
  }
}

/// Lens round trips (pixels): camera pixel -> ray -> pixel through the fixed Newton
/// undistortion. Measured at most 6.8e-5 over a 65 x 65 grid of each test lens, 1.7e-5 at the
/// corners (2026-12-15); the bound is 1.5 times the worst.
constexpr float kLensRoundTripPx = 1e-4f;
/// A direction 1e-8 rad off the optical axis lands 1e-8 f from the principal point: float
/// resolution at 160 px is 1.5e-5 px.
constexpr float kTinyAnglePx = 3e-5f;
/// Float lens against OpenCV's formulas in double (pixels): a few float ulps at 300 px
/// (3e-5 each).
constexpr double kOpenCvFormulaPx = 1e-4;

const std::vector<CameraModel>& lenses() {
  static const std::vector<CameraModel> l = {test::wideFisheye(), test::sharpFisheye(),
                                             test::barrelRadTan()};
  return l;
}

TEST(Geometry, LensModelsRoundTripAtCornersAxisAndTinyAngles) {
  for (const CameraModel& cam : lenses()) {
    ASSERT_FALSE(cameraModelProblem(cam).has_value()) << *cameraModelProblem(cam);
    const float w = float(cam.width), h = float(cam.height);
    for (float u : {-0.5f, 0.0f, 0.25f * w, cam.cx, w - 1.0f, w - 0.5f})
      for (float v : {-0.5f, 0.5f, cam.cy, 0.5f * h + 3.25f, h - 0.5f}) {
        const glm::vec3 ray = cameraRay(cam, u, v);
        EXPECT_NEAR(glm::length(ray), 1.0f, 1e-6f);
        const auto uv = projectToCamera(cam, ray);
        ASSERT_TRUE(uv.has_value()) << toString(cam.kind) << " " << u << "," << v;
        EXPECT_NEAR(uv->x, u, kLensRoundTripPx) << toString(cam.kind) << " " << u << "," << v;
        EXPECT_NEAR(uv->y, v, kLensRoundTripPx) << toString(cam.kind) << " " << u << "," << v;
      }
    // The optical axis is the principal point both ways.
    const glm::vec2 axis = *projectToCamera(cam, {1, 0, 0});
    EXPECT_FLOAT_EQ(axis.x, cam.cx);
    EXPECT_FLOAT_EQ(axis.y, cam.cy);
    const glm::vec3 ray = cameraRay(cam, cam.cx, cam.cy);
    EXPECT_FLOAT_EQ(ray.x, 1.0f);
    EXPECT_EQ(ray.y, 0.0f);
    EXPECT_EQ(ray.z, 0.0f);
    // 1e-8 rad off-axis, left (+y) and up (+z): no 0/0, the first-order offset.
    constexpr float kTiny = 1e-8f;
    const glm::vec2 left = *projectToCamera(cam, {1, kTiny, 0});
    const glm::vec2 up = *projectToCamera(cam, {1, 0, kTiny});
    EXPECT_NEAR(left.x, cam.cx - cam.fx * kTiny, kTinyAnglePx) << toString(cam.kind);
    EXPECT_FLOAT_EQ(left.y, cam.cy);
    EXPECT_FLOAT_EQ(up.x, cam.cx);
    EXPECT_NEAR(up.y, cam.cy - cam.fy * kTiny, kTinyAnglePx) << toString(cam.kind);
    // A pixel 1e-3 px left of the principal point: about 4e-6 rad, relative error 1e-3.
    const float u_tiny = cam.cx - 1e-3f;
    const glm::vec3 tiny = cameraRay(cam, u_tiny, cam.cy);
    const double expected = (double(cam.cx) - double(u_tiny)) / cam.fx;
    EXPECT_NEAR(tiny.y, expected, 1e-3 * expected) << toString(cam.kind);
    EXPECT_TRUE(std::isfinite(tiny.x) && std::isfinite(tiny.z));
  }
}

/// OpenCV's projection in double and in OpenCV's axes (x right, y down, z forward; the
/// cv::fisheye and calib3d documentation), for the camera-frame direction d of ours.
glm::dvec2 openCvProject(const CameraModel& cam, glm::dvec3 d) {
  const double X = -d.y, Y = -d.z, Z = d.x;  // x_cv = -y, y_cv = -z, z_cv = x
  const auto& k = cam.distortion;
  double xd, yd;
  if (cam.kind == CameraKind::kFisheye) {
    const double r = std::hypot(X, Y), theta = std::atan2(r, Z), t2 = theta * theta;
    const double theta_d =
        theta * (1 + k[0] * t2 + k[1] * t2 * t2 + k[2] * t2 * t2 * t2 + k[3] * t2 * t2 * t2 * t2);
    xd = theta_d / r * X;
    yd = theta_d / r * Y;
  } else {
    const double x = X / Z, y = Y / Z, r2 = x * x + y * y;
    const double radial = 1 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2;
    xd = x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x);
    yd = y * radial + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y;
  }
  return {cam.fx * xd + cam.cx, cam.fy * yd + cam.cy};
}

TEST(Geometry, LensModelsAreOpenCvsInOurAxes) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-1.0, 1.0);
  for (const CameraModel& cam : lenses()) {
    double worst = 0;
    int on_frame = 0;
    for (int i = 0; i < 2000; ++i) {
      const double z = 0.8 * angle(rng);  // last first: see test::draw3
      const double y = angle(rng);
      const glm::dvec3 d = glm::normalize(glm::dvec3(1.0, y, z));
      const auto uv = projectToCamera(cam, glm::vec3(d));
      if (!uv || !insideFrame(cam, *uv)) continue;
      ++on_frame;
      worst = std::max(worst, glm::length(glm::dvec2(*uv) - openCvProject(cam, d)));
    }
    EXPECT_GT(on_frame, 200) << toString(cam.kind);
    EXPECT_LT(worst, kOpenCvFormulaPx) << toString(cam.kind);
    std::printf("%s: %d directions on the frame, worst %.2g px from OpenCV's formula\n",
                toString(cam.kind), on_frame, worst);
    // Image left is body +y, image up is body +z.
    EXPECT_LT(projectToCamera(cam, glm::normalize(glm::vec3(1, 0.1f, 0)))->x, cam.cx);
    EXPECT_LT(projectToCamera(cam, glm::normalize(glm::vec3(1, 0, 0.1f)))->y, cam.cy);
  }
}

TEST(Geometry, FisheyeSeesPastNinetyDegreesAndStopsAtItsLimit) {
  const CameraModel cam = test::wideFisheye();
  // The corners, and the corner pixels' centres, look behind the image plane (d_x < 0), and
  // those project back onto the frame.
  for (float u : {-0.5f, 0.0f, 319.0f, 319.5f})
    for (float v : {-0.5f, 0.0f, 239.0f, 239.5f}) {
      const glm::vec3 ray = cameraRay(cam, u, v);
      EXPECT_LT(ray.x, 0.0f) << u << "," << v;
      if (u != -0.5f && u != 319.5f && v != -0.5f && v != 239.5f) {
        EXPECT_TRUE(insideFrame(cam, *projectToCamera(cam, ray)));
      }
    }
  // Horizontal field of view 150 deg: the edge rays are 75 deg off-axis.
  EXPECT_NEAR(glm::degrees(std::acos(cameraRay(cam, -0.5f, cam.cy).x)), 75.0f, 1e-3f);
  // Projection stops past the monotonic range and straight behind.
  ASSERT_GT(cam.limit, glm::radians(100.0f));
  ASSERT_LE(cam.limit, kFisheyeMaxThetaRad);
  const float past = cam.limit + 0.01f;
  EXPECT_FALSE(projectToCamera(cam, {std::cos(past), std::sin(past), 0}).has_value());
  EXPECT_TRUE(projectToCamera(cam, {std::cos(cam.limit - 0.01f), std::sin(cam.limit - 0.01f), 0})
                  .has_value());
  EXPECT_FALSE(projectToCamera(cam, {-1, 0, 0}).has_value());
  // A lens whose theta_d turns back inside 150 deg: its limit is the turning point.
  const std::array<float, 5> folding = {-0.2f, 0.0f, 0.0f, 0.0f, 0.0f};
  const float turn = std::sqrt(1.0f / 0.6f);  // 1 - 0.6 t^2 = 0
  EXPECT_NEAR(lensLimit(CameraKind::kFisheye, folding), turn, 1e-5f);
  EXPECT_LE(lensLimit(CameraKind::kFisheye, folding), turn);
  // The radtan limit is where r (1 + k1 r^2) turns: 1 + 3 k1 r^2 = 0.
  EXPECT_NEAR(lensLimit(CameraKind::kRadTan, {-0.2f, 0, 0, 0, 0}), 1.0f / 0.6f, 1e-5f);
  EXPECT_EQ(lensLimit(CameraKind::kRadTan, {0.1f, 0, 0, 0, 0}), std::numeric_limits<float>::max());
}

TEST(Geometry, CameraModelProblemRefusesAbsurdModels) {
  EXPECT_FALSE(cameraModelProblem(defaultPinhole()).has_value());
  EXPECT_FALSE(cameraModelProblem(defaultEquiangular()).has_value());
  auto refused = [](CameraModel c, const std::string& what) {
    const auto p = cameraModelProblem(c);
    EXPECT_TRUE(p.has_value()) << what;
    if (p) {
      EXPECT_EQ(p->find('\n'), std::string::npos) << *p;
    }
  };
  CameraModel c = defaultPinhole();
  c.fx = -5;
  refused(c, "negative focal");
  c.fx = std::numeric_limits<float>::infinity();
  refused(c, "infinite focal");
  c = defaultPinhole();
  c.fy = std::numeric_limits<float>::quiet_NaN();
  refused(c, "NaN focal");
  c = defaultPinhole();
  c.cx = 400;
  refused(c, "principal point outside");
  c = defaultPinhole();
  c.distortion[0] = 0.1f;
  refused(c, "pinhole with coefficients");
  c = test::wideFisheye();
  c.limit = 1.0f;
  refused(c, "limit not set by makeLens");
  // theta_d turns back at 74 deg, inside the frame's 94 deg corners.
  const CameraModel w = test::wideFisheye();
  refused(makeLens(CameraKind::kFisheye, 320, 240, w.fx, w.fy, w.cx, w.cy, {-0.2f, 0, 0, 0, 0}),
          "fisheye not monotonic over the frame");
  const auto p = cameraModelProblem(
      makeLens(CameraKind::kRadTan, 320, 240, 150, 150, 159.5f, 119.5f, {-0.4f, 0, 0, 0, 0}));
  ASSERT_TRUE(p.has_value());
  EXPECT_NE(p->find("monotonic"), std::string::npos) << *p;
  // An all-zero radtan is the pinhole.
  EXPECT_EQ(makeLens(CameraKind::kRadTan, 320, 240, 277, 277, 159.5f, 119.5f, {}).kind,
            CameraKind::kPinhole);
}

TEST(Binning, ListsEveryFrameThatCoversAPixel) {
  const Rgba8Image world = proceduralWorld(256);
  for (const CameraModel& cam :
       {defaultPinhole(), defaultEquiangular(), test::wideFisheye(), test::barrelRadTan()})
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

/// Fraction of covered pixels where GPU and CPU agree within one level. Measured 1.0 in eight
/// cases, 0.9999986 (one pixel) in 900_cylindrical_equiangular_latest_16 and 0.9999971 (one
/// pixel) in 600_cylindrical_radtan_latest_12 (2026-12-15); the bound allows 1e-5 of the
/// covered pixels to differ (was 1e-3).
constexpr double kMinGpuCpuAgreement = 0.99999;

class GpuMatchesCpu : public ::testing::TestWithParam<Case> {};

/// The test camera of each kind: the defaults, the 150 deg fisheye and the barrel lens.
CameraModel cameraOf(CameraKind kind) {
  switch (kind) {
    case CameraKind::kPinhole:
      return defaultPinhole();
    case CameraKind::kEquiangular:
      return defaultEquiangular();
    case CameraKind::kFisheye:
      return test::wideFisheye();
    case CameraKind::kRadTan:
      return test::barrelRadTan();
  }
  return {};
}

TEST_P(GpuMatchesCpu, OnNearlyEveryCoveredPixel) {
  UKFPANO_REQUIRE_GPU();
  const Case c = GetParam();
  const CameraModel cam = cameraOf(c.camera);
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
  std::printf("%s: coverage %.4f, agreement %.7f, max difference %d levels\n", name(c).c_str(),
              double(a.covered) / (double(job.pano.width) * job.pano.height), a.fraction(),
              a.max_diff);
  expectNoValidationMessages();
}

// Coverage bounds 2-3 % below the measured coverage (2026-12-15, in order: 0.735, 0.832, 0.586,
// 0.792, 0.757, 0.915, then the lenses 0.997, 0.997, 0.797, 0.794; the bound was 1/20 for every
// case).
INSTANTIATE_TEST_SUITE_P(
    Renderer, GpuMatchesCpu,
    ::testing::Values(
        Case{512, Projection::kEquirect, CameraKind::kPinhole, Blend::kFeather, 20, 0.72},
        Case{1024, Projection::kEquirect, CameraKind::kPinhole, Blend::kLatest, 30, 0.81},
        Case{777, Projection::kEquirect, CameraKind::kEquiangular, Blend::kFeather, 12, 0.57},
        Case{640, Projection::kCylindrical, CameraKind::kPinhole, Blend::kFeather, 20, 0.77},
        Case{900, Projection::kCylindrical, CameraKind::kEquiangular, Blend::kLatest, 16, 0.74},
        Case{2048, Projection::kEquirect, CameraKind::kPinhole, Blend::kFeather, 40, 0.89},
        Case{1024, Projection::kEquirect, CameraKind::kFisheye, Blend::kFeather, 12, 0.97},
        Case{700, Projection::kCylindrical, CameraKind::kFisheye, Blend::kLatest, 10, 0.97},
        Case{800, Projection::kEquirect, CameraKind::kRadTan, Blend::kFeather, 16, 0.77},
        Case{600, Projection::kCylindrical, CameraKind::kRadTan, Blend::kLatest, 12, 0.77}),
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

/// Both ways frames reach the shader, forced on whatever device the tests run on (lavapipe in
/// CI, where auto picks the host-visible one): the same image byte for byte, in one batch and in
/// batches of 3 frames (so the staged path's two slots are each reused several times), with
/// progress reports that grow to their total.
TEST(GpuRenderer, StagedAndHostVisibleUploadsGiveTheSameImage) {
  UKFPANO_REQUIRE_GPU();
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = proceduralWorld(512);
  const auto R = hardOrientations(13);
  const FrameStack frames = framesOf(cam, world, R);
  const CompositeJob job = jobOf({600, 300}, cam, Blend::kFeather, frames, R);
  EXPECT_EQ(GpuRenderer(*gpuContext()).upload(), gpuContext()->hostVisibleDeviceLocalMemory()
                                                     ? FrameUpload::kHostVisible
                                                     : FrameUpload::kStaged);
  for (std::uint32_t per_batch : {0u, 3u}) {
    std::vector<Rgba8Image> images;
    for (FrameUpload upload : {FrameUpload::kHostVisible, FrameUpload::kStaged}) {
      std::size_t last_done = 0, last_total = 0;
      GpuRenderOptions options;
      options.upload = upload;
      options.max_frames_per_batch = per_batch;
      options.progress = [&](std::size_t done, std::size_t total) {
        EXPECT_GT(done, last_done) << toString(upload);
        last_done = done;
        last_total = total;
      };
      GpuRenderer gpu(*gpuContext(), options);
      EXPECT_EQ(gpu.upload(), upload);
      RenderStats stats;
      images.push_back(gpu.render(job, job.fullRegion(), &stats));
      EXPECT_EQ(stats.batches, per_batch ? (job.size() + per_batch - 1) / per_batch : 1)
          << toString(upload);
      EXPECT_EQ(last_done, last_total) << toString(upload);
      // Rendered twice with the same renderer: the cached buffers are reused.
      last_done = 0;
      EXPECT_EQ(gpu.render(job, job.fullRegion()).pixels, images.back().pixels) << toString(upload);
    }
    EXPECT_EQ(images[0].pixels, images[1].pixels) << per_batch << " frames per batch";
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
/// 0.998826 (pinhole), 0.998825 (equiangular), 0.999882 (fisheye) and 0.999138 (radtan)
/// (2026-12-15); the bound allows 11 % more disagreeing values than the worst (1.3e-3
/// against 1.17e-3; was 0.998).
constexpr double kMinSynthAgreement = 0.9987;

TEST(Synth, GpuMatchesCpu) {
  UKFPANO_REQUIRE_GPU();
  const Rgba8Image world = proceduralWorld(1024);
  for (const CameraModel& cam :
       {defaultPinhole(), defaultEquiangular(), test::wideFisheye(), test::barrelRadTan()}) {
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
    std::printf("synth %s: %.6f of values within one level\n", toString(cam.kind),
                double(close) / double(g.rgba.size()));
  }
  expectNoValidationMessages();
}

}  // namespace
}  // namespace ukfpano::test
