// Camera clock offset from images and rotations: frames synthesised from Vicon sets with known
// offsets, the shared fixture (+0.120 s), and a refusal when the motion does not constrain it.
#include <cmath>

#include "lens_support.hpp"
#include "render_support.hpp"
#include "ukfpano/align/time_offset.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/render/frame_rotations.hpp"

namespace ukfpano::test {
namespace {

using namespace ukfpano::render;
using namespace ukfpano::sim;
using align::estimateTimeOffset;

/// Frames of `world` at `rate_hz` along the log, stamped ts = t_capture + offset.
FrameStack synthAlong(const RotationLog& log, const Rgba8Image& world, double rate_hz,
                      double offset_s, const CameraModel& camera = defaultPinhole()) {
  SynthJob s;
  s.camera = camera;
  s.world = &world;
  s.supersample = 1;
  addFramesAlong(s, log, rate_hz, offset_s);
  return synthesizeCpu(s);
}

struct Case {
  int set;
  double rate_hz;
  double offset_s;
  double max_error_s, max_uncertainty_s, min_confidence;  ///< bounds
};

/// Bounds measured 2026-12-15 (on the row's right: error, uncertainty, confidence): error and
/// uncertainty + 10-15 % (rounded), or a small absolute margin for set 8's error; confidence
/// allowing 15-20 % more of 1 - confidence. The target was 10 ms for error and
/// uncertainty, 0.3 for the confidence.
constexpr Case kCases[] = {
    {1, 10, -0.37, 0.35e-3, 0.12e-3, 0.81},   // 0.312 ms, 0.109 ms, 0.841
    {4, 20, 0.45, 0.14e-3, 0.14e-3, 0.72},    // 0.125 ms, 0.122 ms, 0.761
    {8, 15, -0.25, 0.02e-3, 0.015e-3, 0.84},  // -0.008 ms, 0.013 ms, 0.864
};

TEST(TimeAlignment, RecoversKnownOffsetsOnViconSets) {
  const auto world_file = dataDir() / "worlds/jordan_pond_4096x2048.jpg";
  UKFPANO_REQUIRE_DATA(world_file);
  const Rgba8Image world = media::readImage(world_file);
  for (const Case& c : kCases) {
    UKFPANO_REQUIRE_DATA(viconFile(c.set));
    const RotationLog log = io::loadVicon(viconFile(c.set)).rotations;
    const FrameStack frames = synthAlong(log, world, c.rate_hz, c.offset_s);
    const auto r = estimateTimeOffset(frames, defaultPinhole(), log);
    ASSERT_TRUE(r.ok()) << "set " << c.set << ": " << r.reason();
    EXPECT_NEAR(r->offset_s, c.offset_s, c.max_error_s) << "set " << c.set;
    EXPECT_LT(r->uncertainty_s, c.max_uncertainty_s) << "set " << c.set;
    EXPECT_GT(r->confidence, c.min_confidence) << "set " << c.set;
  }
}

/// How far off the estimate a centred search starts from is (s), and how close its result
/// must come to the full search's: the same minimum (the grids coincide; the pairs differ a
/// little, since a narrower search leaves fewer frames near the log's ends out). Measured
/// 2.3 us apart.
constexpr double kRoughEstimateErrorS = 0.013, kSameMinimumS = 1e-3;

TEST(TimeAlignment, FindsTheSharedFixtureOffset) {
  const auto fixture = dataDir() / "synthetic/cam8_jordan_pond_1hz.mat";
  UKFPANO_REQUIRE_DATA(fixture);
  const FrameStack frames = io::loadCameraFile(fixture);
  const auto r =
      estimateTimeOffset(frames, defaultPinhole(), io::loadVicon(viconFile(8)).rotations);
  ASSERT_TRUE(r.ok()) << r.reason();
  EXPECT_NEAR(r->offset_s, 0.120, fixture_offset::kMaxErrorS);
  // Searched about an estimate of it a few milliseconds off (as the gyro-against-images offset
  // is: docs/alignment.md), the same minimum, from fewer evaluations.
  const auto centred = estimateTimeOffset(
      frames, defaultPinhole(), io::loadVicon(viconFile(8)).rotations,
      {.search_s = 0.3, .centre_s = 0.120 + kRoughEstimateErrorS, .centre_is_estimate = true});
  ASSERT_TRUE(centred.ok()) << centred.reason();
  EXPECT_NEAR(centred->offset_s, r->offset_s, kSameMinimumS);
  EXPECT_LT(centred->evaluations, r->evaluations);
}

TEST(TimeAlignment, RefusesWhenTheCameraDoesNotMove) {
  const Rgba8Image world = proceduralWorld(1024);
  RotationLog still;
  for (int i = 0; i <= 1000; ++i) {
    still.t.push_back(0.01 * i);
    still.q_world_body.push_back(Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ())));
    still.valid.push_back(true);
  }
  const FrameStack frames = synthAlong(still, world, 10, 0.2);
  const auto r = estimateTimeOffset(frames, defaultPinhole(), still);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.reason().find("does not constrain"), std::string::npos) << r.reason();
  // About an estimate: refused from the five evaluations around it.
  const auto centred = estimateTimeOffset(frames, defaultPinhole(), still,
                                          {.search_s = 0.3, .centre_is_estimate = true});
  ASSERT_FALSE(centred.ok());
  EXPECT_NE(centred.reason().find("is no lower than 0.12 and 0.24 s from it"), std::string::npos)
      << centred.reason();
}

TEST(TimeAlignment, RefusesWithTooFewFrames) {
  const Rgba8Image world = proceduralWorld(256);
  RotationLog log;
  for (int i = 0; i <= 100; ++i) {
    log.t.push_back(0.01 * i);
    log.q_world_body.push_back(Quat(Eigen::AngleAxisd(0.01 * i, Vec3::UnitZ())));
    log.valid.push_back(true);
  }
  const FrameStack frames = synthAlong(log, world, 2, 0.0);  // 3 frames in 1 s
  const auto r = estimateTimeOffset(frames, defaultPinhole(), log);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.reason().find("frame pairs"), std::string::npos) << r.reason();
}

/// Offset error through each camera model on the same procedural motion (s). Measured -0.03 ms
/// (pinhole), +0.07 ms (150 deg fisheye, whose corner rays look past 90 deg) and -0.07 ms
/// (barrel radtan) (2026-12-15); the bound allows 40 % more (the target was 10 ms).
constexpr double kLensOffsetMaxErrorS = 0.1e-3;

TEST(TimeAlignment, RecoversAKnownOffsetThroughEveryCameraModel) {
  const Rgba8Image world = proceduralWorld(1024);
  RotationLog log;
  for (int i = 0; i <= 400; ++i) {
    const double t = 0.01 * i;
    log.t.push_back(t);
    log.q_world_body.push_back(Quat(Eigen::AngleAxisd(0.6 * std::sin(1.3 * t), Vec3::UnitZ()) *
                                    Eigen::AngleAxisd(0.3 * std::sin(0.7 * t + 1), Vec3::UnitY()) *
                                    Eigen::AngleAxisd(0.2 * std::sin(2.1 * t), Vec3::UnitX())));
    log.valid.push_back(true);
  }
  constexpr double kOffsetS = 0.13;
  for (const CameraModel& cam : {defaultPinhole(), wideFisheye(), barrelRadTan()}) {
    const FrameStack frames = synthAlong(log, world, 8, kOffsetS, cam);
    const auto r = estimateTimeOffset(frames, cam, log);
    ASSERT_TRUE(r.ok()) << toString(cam.kind) << ": " << r.reason();
    EXPECT_NEAR(r->offset_s, kOffsetS, kLensOffsetMaxErrorS) << toString(cam.kind);
    std::printf("%s: offset error %+.2f ms, uncertainty %.2f ms, confidence %.3f\n",
                toString(cam.kind), 1e3 * (r->offset_s - kOffsetS), 1e3 * r->uncertainty_s,
                r->confidence);
  }
}

}  // namespace
}  // namespace ukfpano::test
