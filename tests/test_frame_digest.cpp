// The frame digest (align::FrameDigest): built batch by batch it gives the stages exactly what
// the whole stack gives them (time offset, image rotations, registration, the seam check in a
// sliding window), and a pass over a reader holds one batch of pixels, not the recording.
#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "render_support.hpp"
#include "ukfpano/align/frame_agreement.hpp"
#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/align/imu_to_camera.hpp"
#include "ukfpano/align/registration.hpp"
#include "ukfpano/align/time_offset.hpp"
#include "ukfpano/render/frame_rotations.hpp"
#include "ukfpano/sim/synth.hpp"

namespace ukfpano::test {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
/// The frames' clock offset of the scene (ts = t_capture + offset).
constexpr double kSceneOffsetS = 0.05;
/// Frames per batch of the batched digests: not a divisor of the frame count.
constexpr std::size_t kBatch = 7;
/// The seam check's: smaller than its gap of 3 (frames 1.5 s apart still overlap on the pan),
/// so its pairs cross batches.
constexpr std::size_t kSeamBatch = 2;

struct Scene {
  RotationLog truth;
  FrameStack frames;
};

/// A pan of 150 deg with a nod at 100 Hz; frames of the built-in world along it at 2 Hz.
const Scene& scene() {
  static const Scene s = [] {
    static const Rgba8Image world = sim::proceduralWorld(2048);
    Scene out;
    for (int i = 0; i <= 1200; ++i) {
      const double t = 0.01 * i;
      out.truth.t.push_back(t);
      out.truth.q_world_body.push_back(Quat(Eigen::AngleAxisd(0.22 * t, Vec3::UnitZ()) *
                                            Eigen::AngleAxisd(0.15 * std::sin(t), Vec3::UnitY())));
      out.truth.valid.push_back(true);
    }
    sim::SynthJob job;
    job.camera = render::defaultPinhole();
    job.world = &world;
    job.supersample = 2;
    sim::addFramesAlong(job, out.truth, 2.0, kSceneOffsetS);
    out.frames = sim::synthesizeCpu(job);
    return out;
  }();
  return s;
}

/// The truth turned by a smooth drift (up to ~1.5 deg): a prior for registration to correct.
RotationLog drifted(const RotationLog& truth) {
  RotationLog p = truth;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double t = p.t[i];
    p.q_world_body[i] =
        expMap(kDeg * Vec3(std::sin(0.5 * t), std::cos(0.3 * t), 0.1 * t)) * truth.q_world_body[i];
  }
  return p;
}

/// The frames of `stack` in batches of kBatch, then an empty stack: a FrameReader's next().
std::function<FrameStack()> batchesOf(const FrameStack& stack, std::size_t batch = kBatch) {
  return [&stack, batch, at = std::size_t(0)]() mutable {
    FrameStack b;
    b.width = stack.width;
    b.height = stack.height;
    const std::size_t end = std::min(stack.count(), at + batch);
    for (; at < end; ++at) {
      b.ts.push_back(stack.ts[at]);
      b.rgba.insert(b.rgba.end(), stack.frame(at), stack.frame(at) + stack.frameBytes());
    }
    return b;
  };
}

align::DigestOptions everything(const align::RegistrationOptions& registration) {
  return {.time_offset_levels = true,
          .features = {align::FeatureSettings{}, align::featureSettings(registration)},
          .threads = 0};
}

TEST(FrameDigest, BatchedDigestGivesTheTimeOffsetOfTheStack) {
  const Scene& s = scene();
  const align::FrameDigest digest = align::digestBatches(batchesOf(s.frames), everything({}));
  ASSERT_EQ(digest.count(), s.frames.count());
  const auto from_stack = align::estimateTimeOffset(s.frames, render::defaultPinhole(), s.truth);
  const auto from_digest = align::estimateTimeOffset(digest, render::defaultPinhole(), s.truth);
  ASSERT_TRUE(from_stack.ok()) << from_stack.reason();
  ASSERT_TRUE(from_digest.ok()) << from_digest.reason();
  EXPECT_EQ(from_digest->offset_s, from_stack->offset_s);
  EXPECT_EQ(from_digest->uncertainty_s, from_stack->uncertainty_s);
  EXPECT_EQ(from_digest->confidence, from_stack->confidence);
  EXPECT_EQ(from_digest->pairs, from_stack->pairs);
  EXPECT_EQ(from_digest->evaluations, from_stack->evaluations);
}

TEST(FrameDigest, BatchedDigestGivesTheImageRotationsOfTheStack) {
  const Scene& s = scene();
  const align::FrameDigest digest = align::digestBatches(batchesOf(s.frames), everything({}));
  const auto a = align::measureImageRotations(s.frames, render::defaultPinhole());
  const auto b = align::measureImageRotations(digest, render::defaultPinhole());
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].i, b[k].i);
    EXPECT_EQ(a[k].j, b[k].j);
    EXPECT_EQ(a[k].inliers, b[k].inliers);
    EXPECT_EQ(a[k].R_j_i, b[k].R_j_i) << "pair " << k;
    EXPECT_EQ(a[k].weight, b[k].weight) << "pair " << k;
  }
}

void expectSameRegistration(const align::Registration& a, const align::Registration& b) {
  EXPECT_EQ(a.frame_index, b.frame_index);
  EXPECT_EQ(a.frame_times, b.frame_times);
  EXPECT_EQ(a.report.summary(), b.report.summary());
  EXPECT_EQ(a.report.matches_used, b.report.matches_used);
  EXPECT_EQ(a.report.mean_features, b.report.mean_features);
  EXPECT_EQ(a.report.residual_rms_px_after, b.report.residual_rms_px_after);
  ASSERT_EQ(a.q_world_cam.size(), b.q_world_cam.size());
  for (std::size_t k = 0; k < a.q_world_cam.size(); ++k)
    EXPECT_EQ(a.q_world_cam[k].coeffs(), b.q_world_cam[k].coeffs()) << "frame " << k;
  ASSERT_EQ(a.rotations.size(), b.rotations.size());
  for (std::size_t k = 0; k < a.rotations.size(); ++k)
    ASSERT_EQ(a.rotations.q_world_body[k].coeffs(), b.rotations.q_world_body[k].coeffs());
}

TEST(FrameDigest, BatchedDigestGivesTheRegistrationOfTheStack) {
  const Scene& s = scene();
  const RotationLog prior = drifted(s.truth);
  // AKAZE: a second feature set beside the default one, picked by the options.
  for (const align::FeatureKind kind : {align::FeatureKind::kOrb, align::FeatureKind::kAkaze}) {
    align::RegistrationOptions o;
    o.features = kind;
    const align::FrameDigest digest = align::digestBatches(batchesOf(s.frames), everything(o));
    const auto a =
        align::refineRotations(s.frames, render::defaultPinhole(), prior, kSceneOffsetS, {}, o);
    const auto b =
        align::refineRotations(digest, render::defaultPinhole(), prior, kSceneOffsetS, {}, o);
    ASSERT_TRUE(a.ok()) << a.reason();
    ASSERT_TRUE(b.ok()) << b.reason();
    EXPECT_EQ(a->report.frames_linked, s.frames.count()) << a->report.summary();
    expectSameRegistration(*a, *b);
  }
}

TEST(FrameAgreementStream, BatchesGiveTheFiguresOfTheWholeStack) {
  const Scene& s = scene();
  const render::CameraModel cam = render::defaultPinhole();
  const render::MatchedFrames truth = render::matchFrames(s.frames.ts, s.truth, kSceneOffsetS);
  const render::MatchedFrames prior =
      render::matchFrames(s.frames.ts, drifted(s.truth), kSceneOffsetS);
  for (const std::size_t gap : {std::size_t(1), std::size_t(3)}) {
    align::FrameAgreementStream stream(cam, {truth, prior}, {.gap = gap});
    const auto next = batchesOf(s.frames, kSeamBatch);
    for (FrameStack b = next(); b.count() > 0; b = next()) stream.add(b);
    EXPECT_EQ(stream.framesSeen(), s.frames.count());
    for (std::size_t set = 0; set < 2; ++set) {
      const auto whole =
          align::frameAgreement(s.frames, cam, set == 0 ? truth : prior, {.gap = gap});
      const auto streamed = stream.result(set);
      ASSERT_TRUE(whole && streamed) << "gap " << gap;
      EXPECT_EQ(streamed->pairs, s.frames.count() - gap);
      EXPECT_EQ(streamed->pairs, whole->pairs);
      EXPECT_EQ(streamed->psnr_db, whole->psnr_db) << "gap " << gap << ", set " << set;
      EXPECT_EQ(streamed->mean_abs_diff, whole->mean_abs_diff);
      EXPECT_EQ(streamed->mean_overlap, whole->mean_overlap);
    }
  }
}

TEST(FrameDigest, SubsetSharesTheFeaturesAndKeepsTheOrderAsked) {
  const Scene& s = scene();
  const align::FrameDigest digest = align::digestBatches(batchesOf(s.frames), everything({}));
  const align::FrameDigest sub = digest.subset({5, 2});
  ASSERT_EQ(sub.count(), 2u);
  EXPECT_EQ(sub.ts[0], digest.ts[5]);
  EXPECT_EQ(sub.ts[1], digest.ts[2]);
  EXPECT_EQ(sub.grey_fine[0], digest.grey_fine[5]);
  EXPECT_EQ(sub.features[0][1], digest.features[0][2]);  // the same object, not a copy
  align::FrameDigest released = digest;
  released.releaseLevels();
  EXPECT_FALSE(released.hasLevels());
  EXPECT_LT(released.bytes(), digest.bytes());
}

/// Heap bytes in use (every arena, mmapped blocks included).
std::size_t heapInUse() {
  const struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}

/// 320 x 240 frames; a textured world would give ~2000 features each (~100 kB, what the digest
/// is for): these are flat grey, so the digest is small and the heap measures the pixels in
/// flight.
constexpr int kMemW = 320, kMemH = 240;
constexpr std::size_t kMemFrames = 640, kMemBatch = 16;
/// The pass may hold the batch being digested, the one the reader builds and the allocator's
/// slack: at most this many batches' bytes above the heap at the start (the recording is 40
/// batches).
constexpr double kMaxBatchesAlive = 4.0;

TEST(FrameDigest, APassOverAReaderHoldsABatchOfPixelsNotTheRecording) {
  // The allocator must report what it holds (a sanitizer's does not): 32 MiB held must show.
  {
    const std::size_t before = heapInUse();
    std::vector<std::uint8_t> probe(32u << 20, 1);
    if (heapInUse() < before + probe.size()) GTEST_SKIP() << "mallinfo2 does not see the heap";
  }
  std::size_t produced = 0, peak = 0;
  const std::size_t start = heapInUse();
  const auto next = [&]() {
    peak = std::max(peak, heapInUse());
    FrameStack b;
    b.width = kMemW;
    b.height = kMemH;
    for (std::size_t k = 0; k < kMemBatch && produced < kMemFrames; ++k, ++produced) {
      b.ts.push_back(0.1 * double(produced));
      b.rgba.resize(b.rgba.size() + b.frameBytes(), 128);
    }
    peak = std::max(peak, heapInUse());
    return b;
  };
  const align::FrameDigest digest = align::digestBatches(
      next, {.time_offset_levels = false, .features = {align::FeatureSettings{}}, .threads = 0});
  ASSERT_EQ(digest.count(), kMemFrames);
  const double batch_bytes = double(kMemBatch) * kMemW * kMemH * 4;
  const double held = double(peak - std::min(peak, start));
  std::printf(
      "pass over %zu frames (%.0f MiB): peak %.1f MiB above the start, digest %.2f MiB: "
      "%.1f batches of pixels\n",
      kMemFrames, double(kMemFrames) * kMemW * kMemH * 4 / 1048576.0, held / 1048576.0,
      double(digest.bytes()) / 1048576.0, (held - double(digest.bytes())) / batch_bytes);
  EXPECT_LT(held, kMaxBatchesAlive * batch_bytes + double(digest.bytes()));
}

}  // namespace
}  // namespace ukfpano::test
