// Photometric models: the vignetting check, gains files and generated gains, synthesised
// exposure changes, and their compensation in the renderer (GPU against the CPU reference;
// an identity model gives the bits of no model).
#include <cmath>
#include <fstream>
#include <random>

#include "lens_support.hpp"
#include "render_support.hpp"
#include "ukfpano/align/detail/photometric_residuals.hpp"
#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/align/photometric.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/gains_file.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/render/photometric.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/stitch.hpp"
#include "ukfpano/render/vulkan_context.hpp"
#include "ukfpano/sim/synth.hpp"

namespace ukfpano {
namespace {

using namespace render;  // NOLINT(google-build-using-namespace)
using test::gpuContext;

TEST(Vignetting, FactorIsHuginsPolynomialInTheHalfDiagonalRadius) {
  const CameraModel cam = defaultPinhole();  // 320 x 240: half-diagonal 200 px
  const Vignetting v{-0.3f, 0.1f, -0.05f};
  const float scale = vignettingScale(cam);
  EXPECT_FLOAT_EQ(vignettingFactor(cam, v, scale, {cam.cx, cam.cy}), 1.0f);
  // (cx + 160, cy + 120) is 200 px from the principal point: r = 1.
  EXPECT_FLOAT_EQ(vignettingFactor(cam, v, scale, {cam.cx + 160.0f, cam.cy + 120.0f}),
                  1.0f - 0.3f + 0.1f - 0.05f);
  EXPECT_FLOAT_EQ(vignettingFactor(cam, v, scale, {cam.cx, cam.cy + 100.0f}),
                  1.0f - 0.3f * 0.25f + 0.1f * 0.0625f - 0.05f * 0.015625f);
  EXPECT_NEAR(maxVignettingRadius(cam), std::hypot(160.0, 120.0) / 200.0, 1e-12);
}

TEST(Vignetting, RefusesAPolynomialThatReachesZeroInsideTheFrame) {
  const CameraModel cam = defaultPinhole();
  EXPECT_FALSE(vignettingProblem(cam, {}));
  EXPECT_FALSE(vignettingProblem(cam, {-0.35f, 0.0f, 0.0f}));     // 0.65 at the corners
  EXPECT_FALSE(vignettingProblem(cam, {0.2f, 0.1f, 0.0f}));       // brightening is allowed
  const auto zero = vignettingProblem(cam, {-1.0f, 0.0f, 0.0f});  // 0 at r = 1
  ASSERT_TRUE(zero);
  EXPECT_NE(zero->find("inside the frame"), std::string::npos) << *zero;
  // (1 - 2 s)^2, s = r^2: 1 at the centre and near 1 at the corners, 0 at r = 0.707 between.
  EXPECT_TRUE(vignettingProblem(cam, {-4.0f, 4.0f, 0.0f}));
  EXPECT_TRUE(vignettingProblem(cam, {NAN, 0.0f, 0.0f}));
  // A principal point off the centre reaches farther corners: r up to 1.5 here.
  CameraModel off = cam;
  off.cx = 0.0f;
  off.cy = 0.0f;
  EXPECT_FALSE(vignettingProblem(cam, {-0.5f, 0.0f, 0.0f}));
  EXPECT_TRUE(vignettingProblem(off, {-0.5f, 0.0f, 0.0f}));
}

class GainsFile : public test::TempDirTest {};

TEST_F(GainsFile, RoundTripsGreyAndColourGains) {
  const std::vector<glm::vec3> grey = {glm::vec3(0.5f), glm::vec3(1.25f), glm::vec3(1.0f)};
  media::writeGainsFile(dir_ / "grey.txt", grey);
  EXPECT_EQ(media::readGainsFile(dir_ / "grey.txt", 3), grey);
  std::ifstream in(dir_ / "grey.txt");
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "0.5");  // one column
  const std::vector<glm::vec3> colour = {glm::vec3(0.5f, 0.6f, 0.7f), glm::vec3(1.0f)};
  media::writeGainsFile(dir_ / "colour.txt", colour);
  EXPECT_EQ(media::readGainsFile(dir_ / "colour.txt"), colour);
}

TEST_F(GainsFile, RefusesBadLinesAndTheWrongCount) {
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  };
  EXPECT_EQ(media::readGainsFile(write("comments.txt", "# gains\n1\n\n  2 \n"), 2).size(), 2u);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"1\n2\n", "holds 2 gains for 3 frames"},
      {"1\n-1\n1\n", "line 2: gain"},
      {"1\n0\n1\n", "not a finite positive number"},
      {"1\nnan\n1\n", "not a finite positive number"},
      {"1\n1 1\n1\n", "line 2 holds 2 numbers"},
      {"1 1 1\n1\n1\n", "line 2 holds 1 numbers, the first 3"},
      {"1\n1x\n1\n", "'1x' is not a number"},
  };
  for (const auto& [text, message] : bad) {
    try {
      media::readGainsFile(write("bad.txt", text), 3);
      ADD_FAILURE() << "accepted " << text;
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(media::readGainsFile(dir_ / "missing.txt"), io::InputError);
}

TEST(LogNormalGains, AreSeededGreyAndHaveTheirSigma) {
  const auto a = sim::logNormalGains(4000, 0.15, 11);
  EXPECT_EQ(a, sim::logNormalGains(4000, 0.15, 11));
  EXPECT_NE(a, sim::logNormalGains(4000, 0.15, 12));
  double sum = 0, sum2 = 0;
  for (const glm::vec3& g : a) {
    EXPECT_TRUE(g.r == g.g && g.g == g.b);
    sum += std::log(g.r);
    sum2 += std::log(g.r) * std::log(g.r);
  }
  const double mean = sum / 4000, sd = std::sqrt(sum2 / 4000 - mean * mean);
  // The standard errors of 4000 draws: 0.0024 for the mean, 0.0017 for the deviation; 4 of each.
  constexpr double kMeanTolerance = 0.01, kSigmaTolerance = 0.007;
  EXPECT_NEAR(mean, 0.0, kMeanTolerance);
  EXPECT_NEAR(sd, 0.15, kSigmaTolerance);
}

TEST(ApplyPhotometric, MultipliesByGainAndFallOffAndClips) {
  const CameraModel cam = defaultPinhole();
  FrameStack frames;
  frames.width = cam.width;
  frames.height = cam.height;
  frames.ts = {0.0, 1.0};
  frames.rgba.assign(2 * frames.frameBytes(), 200);
  const PhotometricModel m{.gains = {glm::vec3(0.5f, 1.0f, 2.0f), glm::vec3(1.0f)},
                           .vignetting = {-0.35f, 0.0f, 0.0f}};
  sim::applyPhotometric(frames, cam, m, 1);
  const std::uint8_t* centre = frames.frame(0) + (120 * 320 + 160) * 4;
  const float V = vignettingFactor(cam, m.vignetting, vignettingScale(cam), {160.0f, 120.0f});
  EXPECT_EQ(centre[0], std::lround(100.0f * V));
  EXPECT_EQ(centre[1], std::lround(200.0f * V));
  EXPECT_EQ(centre[2], 255);  // 400 clips
  EXPECT_EQ(centre[3], 200);  // alpha untouched
  // The corner of the second frame: 200 * 0.65 (r = 0.9975 there).
  const float Vc = vignettingFactor(cam, m.vignetting, vignettingScale(cam), {0.0f, 0.0f});
  EXPECT_EQ(frames.frame(1)[0], std::lround(200.0f * Vc));
  EXPECT_LT(frames.frame(1)[0], 132);
}

/// Frames of the procedural world from hard orientations, perturbed by `model`.
struct PerturbedScene {
  CameraModel cam;
  std::vector<glm::mat3> R;
  FrameStack frames;
  PhotometricModel model;
};

PerturbedScene perturbedScene(const CameraModel& cam, int random_frames) {
  PerturbedScene s{cam, test::hardOrientations(random_frames), {}, {}};
  static const Rgba8Image world = sim::proceduralWorld(1024);
  s.frames = test::framesOf(cam, world, s.R);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> gain(0.6f, 1.6f);
  for (std::size_t k = 0; k < s.R.size(); ++k) {
    const float b = gain(rng);  // last first: see test::draw3
    const float g = gain(rng);
    const float r = gain(rng);
    s.model.gains.emplace_back(r, g, b);
  }
  s.model.vignetting = {-0.3f, 0.05f, -0.02f};
  sim::applyPhotometric(s.frames, cam, s.model, 2);
  return s;
}

// Measured 2026-12-17 (lavapipe): every covered pixel within one level for the pinhole, fisheye
// and radtan cases, all but one (coverage) for the equiangular latest case, with one dispatch and
// with 3 frames a dispatch; the bound is the renderer's (test_render.cpp kMinGpuCpuAgreement).
constexpr double kMinCompensatedAgreement = 0.99999;

TEST(Compensation, GpuMatchesCpuWithGainsAndVignetting) {
  UKFPANO_REQUIRE_GPU();
  const std::vector<std::pair<CameraModel, Blend>> cases = {
      {defaultPinhole(), Blend::kFeather},
      {defaultEquiangular(), Blend::kLatest},
      {test::wideFisheye(), Blend::kFeather},
      {test::barrelRadTan(), Blend::kFeather}};
  GpuRenderer gpu(*gpuContext());
  GpuRenderer gpu3(*gpuContext(), GpuRenderOptions{.max_frames_per_batch = 3});
  for (const auto& [cam, blend] : cases) {
    SCOPED_TRACE(std::string(toString(cam.kind)) + " " + toString(blend));
    const PerturbedScene s = perturbedScene(cam, 9);
    CompositeJob job = test::jobOf({768, 384}, cam, blend, s.frames, s.R);
    setPhotometric(job, s.model);
    const Rgba8Image c = renderCpu(job, job.fullRegion());
    for (GpuRenderer* g : {&gpu, &gpu3}) {
      const test::ImageAgreement a = test::compareImages(g->render(job, job.fullRegion()), c);
      EXPECT_GT(a.covered, 0u);
      EXPECT_GE(a.fraction(), kMinCompensatedAgreement) << "max difference " << a.max_diff;
      std::printf("%s %s: agreement %.7f, max difference %d levels\n", toString(cam.kind),
                  toString(blend), a.fraction(), a.max_diff);
    }
  }
  test::expectNoValidationMessages();
}

// The identity model (gain 1, no fall-off) through the compensating shader and CPU path gives
// the bits of no compensation at all.
TEST(Compensation, IdentityModelRendersTheSameBitsAsNone) {
  UKFPANO_REQUIRE_GPU();
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = sim::proceduralWorld(1024);
  const auto R = test::hardOrientations(13);
  const FrameStack frames = test::framesOf(cam, world, R);
  GpuRenderer gpu(*gpuContext());
  for (Blend blend : {Blend::kFeather, Blend::kLatest}) {
    const CompositeJob plain = test::jobOf({1024, 512}, cam, blend, frames, R);
    CompositeJob identity = plain;
    setPhotometric(identity,
                   PhotometricModel{.gains = std::vector<glm::vec3>(R.size(), glm::vec3(1.0f)),
                                    .vignetting = {}});
    ASSERT_TRUE(identity.compensate);
    const Rgba8Image g = gpu.render(plain, plain.fullRegion());
    EXPECT_GT(g.coveredPixels(), 0u);
    EXPECT_TRUE(g.pixels == gpu.render(identity, identity.fullRegion()).pixels) << "gpu";
    const Rgba8Image c = renderCpu(plain, plain.fullRegion());
    EXPECT_TRUE(c.pixels == renderCpu(identity, identity.fullRegion()).pixels) << "cpu";
  }
  test::expectNoValidationMessages();
}

// Compensating with the model that perturbed the frames brings the panorama back to the clean
// frames' (up to the 8-bit rounding of the perturbed frames and the clipped highlights);
// without it the panorama is far off.
TEST(Compensation, TheTrueModelUndoesThePerturbation) {
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = sim::proceduralWorld(1024);
  const auto R = test::hardOrientations(13);
  const FrameStack clean = test::framesOf(cam, world, R);
  FrameStack dim = clean;
  PhotometricModel model{.gains = {}, .vignetting = {-0.35f, 0.0f, 0.0f}};
  for (std::size_t k = 0; k < R.size(); ++k) model.gains.emplace_back(0.6f + 0.02f * float(k));
  sim::applyPhotometric(dim, cam, model, 2);
  const Rgba8Image reference =
      renderCpu(test::jobOf({1024, 512}, cam, Blend::kFeather, clean, R), {0, 0, 1024, 512});
  CompositeJob job = test::jobOf({1024, 512}, cam, Blend::kFeather, dim, R);
  const double uncompensated = test::psnrCovered(renderCpu(job, job.fullRegion()), reference);
  setPhotometric(job, model);
  const double compensated = test::psnrCovered(renderCpu(job, job.fullRegion()), reference);
  std::printf("PSNR against the clean frames' panorama: %.2f dB uncompensated, %.2f compensated\n",
              uncompensated, compensated);
  // Measured 2026-12-17: 56.31 dB compensated, 15.74 dB uncompensated.
  constexpr double kMinCompensatedDb = 50.0, kMaxUncompensatedDb = 20.0;
  EXPECT_GT(compensated, kMinCompensatedDb);
  EXPECT_LT(uncompensated, kMaxUncompensatedDb);
}

/// Three rows of frames (pitch -35, 0, +35 deg), one every 20 deg of yaw: each overlaps its row
/// neighbours by two thirds and the next row by a quarter.
std::vector<glm::mat3> sweepRotations() {
  constexpr float d = 3.14159265f / 180.0f;
  std::vector<glm::mat3> R;
  for (int row = -1; row <= 1; ++row)
    for (int k = 0; k < 18; ++k)
      R.push_back(test::rotationFromYawPitchRoll(float(k * 20 - 180 + 10 * row) * d,
                                                 float(35 * row) * d, 0.0f));
  return R;
}

render::MatchedFrames allFrames(const std::vector<glm::mat3>& R) {
  render::MatchedFrames m;
  m.R_world_cam = R;
  for (std::uint32_t k = 0; k < R.size(); ++k) m.frame_index.push_back(k);
  return m;
}

align::FrameDigest gridDigest(const FrameStack& frames) {
  align::DigestOptions o;
  o.time_offset_levels = false;
  o.features.clear();
  o.photometric_grid = true;
  return align::digestFrames(frames, o);
}

/// Largest |g_est / g_true - 1| over frames and channels after removing the gauge (the true
/// gains' geometric mean per channel: the estimate's is 1).
double worstGainError(const std::vector<glm::vec3>& est, const std::vector<glm::vec3>& truth) {
  glm::dvec3 mean(0.0);
  for (const glm::vec3& g : truth) mean += glm::log(glm::dvec3(g));
  mean /= double(truth.size());
  double worst = 0;
  for (std::size_t k = 0; k < truth.size(); ++k)
    for (int c = 0; c < 3; ++c)
      worst = std::max(
          worst, std::abs(double(est[k][c]) / (double(truth[k][c]) / std::exp(mean[c])) - 1.0));
  return worst;
}

/// |V_est / V_true - 1| at the frame's corners (r = 0.9975 for the pinhole).
double cornerVignettingError(const CameraModel& cam, const Vignetting& est,
                             const Vignetting& truth) {
  const float scale = vignettingScale(cam);
  const glm::vec2 corner(0.0f, 0.0f);
  return std::abs(double(vignettingFactor(cam, est, scale, corner)) /
                      double(vignettingFactor(cam, truth, scale, corner)) -
                  1.0);
}

/// The issue's targets (gains within 2 %, vignetting within 2 % at the corners). Measured
/// 2026-12-22 on the sweep below: gains within 0.21 %, the corners within 0.05 %.
constexpr double kMaxGainError = 0.02, kMaxCornerVignettingError = 0.02;

/// The sweep's frames under log-normal gains (sigma 0.15) and a 35 % fall-off at the corners.
struct PerturbedSweep {
  CameraModel cam = defaultPinhole();
  std::vector<glm::mat3> R = sweepRotations();
  PhotometricModel truth{.gains = sim::logNormalGains(R.size(), 0.15, 3),
                         .vignetting = {-0.35f, 0.0f, 0.0f}};
  FrameStack frames;
};

/// The estimate's worst gain error and its fall-off's error at the corners.
struct EstimateErrors {
  double gain = 0, corner = 0;
};

EstimateErrors estimateErrors(const align::PhotometricEstimate& e, const PhotometricModel& truth,
                              const CameraModel& cam) {
  return {worstGainError(e.model.gains, truth.gains),
          cornerVignettingError(cam, e.model.vignetting, truth.vignetting)};
}

PerturbedSweep perturbedSweep() {
  PerturbedSweep s;
  s.frames = test::framesOf(s.cam, sim::proceduralWorld(2048), s.R);
  sim::applyPhotometric(s.frames, s.cam, s.truth, 2);
  return s;
}

TEST(PhotometricEstimate, RecoversLogNormalGainsAndTheFallOff) {
  const auto [cam, R, truth, frames] = perturbedSweep();
  const auto e = align::estimatePhotometric(gridDigest(frames), allFrames(R), cam);
  ASSERT_TRUE(e) << e.reason();
  const auto [gain_error, corner_error] = estimateErrors(*e, truth, cam);
  std::printf(
      "gains within %.2f %%, corner fall-off within %.2f %% (a b c %.3f %.3f %.3f); %zu "
      "pairs, %zu samples, log RMS %.4f -> %.4f, %d iterations, %.2f s\n",
      100 * gain_error, 100 * corner_error, double(e->model.vignetting.a),
      double(e->model.vignetting.b), double(e->model.vignetting.c), e->report.pairs,
      e->report.samples, e->report.rms_before, e->report.rms_after, e->report.iterations,
      e->report.solve_s);
  EXPECT_EQ(e->report.linked, R.size());
  EXPECT_LE(gain_error, kMaxGainError);
  EXPECT_LE(corner_error, kMaxCornerVignettingError);
  EXPECT_LT(e->report.rms_after, e->report.rms_before);
}

// What a long recording gets (the defaults reach it beyond about 1300 frames): samples that do
// not fit one solve (the fall-off from every k-th pair, then the gains from each pair's mean
// ratio), and, beyond about 2000 frames, cones too full to measure every frame of.
TEST(PhotometricEstimate, MeetsTheTargetsInTwoStepsAndWithSampledCones) {
  const auto [cam, R, truth, frames] = perturbedSweep();
  const align::FrameDigest digest = gridDigest(frames);
  const auto one_solve = align::estimatePhotometric(digest, allFrames(R), cam);
  ASSERT_TRUE(one_solve) << one_solve.reason();
  EXPECT_EQ(one_solve->report.fall_off_pairs, 0u);
  align::PhotometricOptions o;
  o.max_samples = int(one_solve->report.samples / 4);
  for (const bool sampled_cones : {false, true}) {
    if (sampled_cones) {
      o.pairs.max_measured_partners = 6;  // fewer than a frame's cone holds here
      o.pairs.sampled_partners = 4;
    }
    const auto e = align::estimatePhotometric(digest, allFrames(R), cam, o);
    ASSERT_TRUE(e) << e.reason();
    const auto [gain_error, corner_error] = estimateErrors(*e, truth, cam);
    std::printf(
        "%s: gains within %.2f %%, corner within %.2f %%; %zu pairs (fall-off from %zu), %zu "
        "samples, log RMS %.4f -> %.4f\n",
        sampled_cones ? "sampled cones, two steps" : "two steps", 100 * gain_error,
        100 * corner_error, e->report.pairs, e->report.fall_off_pairs, e->report.samples,
        e->report.rms_before, e->report.rms_after);
    EXPECT_GT(e->report.fall_off_pairs, 0u);
    EXPECT_LE(e->report.fall_off_pairs * 2 * std::size_t(o.max_samples_per_pair),
              std::size_t(o.max_samples));
    if (sampled_cones)
      EXPECT_LT(e->report.pairs, one_solve->report.pairs);
    else
      EXPECT_EQ(e->report.samples, one_solve->report.samples);
    EXPECT_EQ(e->report.linked, R.size());
    EXPECT_LE(gain_error, kMaxGainError);
    EXPECT_LE(corner_error, kMaxCornerVignettingError);
    EXPECT_LT(e->report.rms_after, e->report.rms_before);
  }
}

TEST(PhotometricEstimate, RecoversWhiteBalancePerChannel) {
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = sim::proceduralWorld(2048);
  const auto R = sweepRotations();
  FrameStack frames = test::framesOf(cam, world, R);
  PhotometricModel truth{.gains = {}, .vignetting = {-0.2f, -0.1f, 0.0f}};
  const auto red = sim::logNormalGains(R.size(), 0.1, 4),
             blue = sim::logNormalGains(R.size(), 0.1, 5);
  for (std::size_t k = 0; k < R.size(); ++k) truth.gains.emplace_back(red[k].r, 1.0f, blue[k].b);
  sim::applyPhotometric(frames, cam, truth, 2);
  const align::FrameDigest digest = gridDigest(frames);
  align::PhotometricOptions o;
  o.per_channel = true;
  // One solve, then the two steps of a long recording (each channel's pair ratios apart).
  for (const int max_samples : {o.max_samples, 2000}) {
    o.max_samples = max_samples;
    const auto e = align::estimatePhotometric(digest, allFrames(R), cam, o);
    ASSERT_TRUE(e) << e.reason();
    EXPECT_EQ(e->report.fall_off_pairs > 0, max_samples == 2000);
    const auto [gain_error, corner_error] = estimateErrors(*e, truth, cam);
    EXPECT_LE(gain_error, kMaxGainError);
    EXPECT_LE(corner_error, kMaxCornerVignettingError);
  }
}

// A frame over a dark blue sea has its red below min_level everywhere: its green and blue still
// link it (before 2026-12-22 a sample needed all three channels, and such frames kept gain 1).
TEST(PhotometricEstimate, LinksFramesByTheirUsableChannels) {
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = sim::proceduralWorld(2048);
  const auto R = sweepRotations();
  FrameStack frames = test::framesOf(cam, world, R);
  for (std::size_t i = 0; i < frames.rgba.size(); i += 4) frames.rgba[i] = 4;
  const PhotometricModel truth{.gains = sim::logNormalGains(R.size(), 0.15, 3),
                               .vignetting = {-0.35f, 0.0f, 0.0f}};
  sim::applyPhotometric(frames, cam, truth, 2);
  const auto e = align::estimatePhotometric(gridDigest(frames), allFrames(R), cam);
  ASSERT_TRUE(e) << e.reason();
  EXPECT_EQ(e->report.linked, R.size());
  EXPECT_LE(worstGainError(e->model.gains, truth.gains), kMaxGainError);
  EXPECT_LE(cornerVignettingError(cam, e->model.vignetting, truth.vignetting),
            kMaxCornerVignettingError);
}

// Clean frames: the estimate is (nearly) the identity.
TEST(PhotometricEstimate, FindsGainOneAndNoFallOffOnCleanFrames) {
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = sim::proceduralWorld(2048);
  const auto R = sweepRotations();
  const FrameStack frames = test::framesOf(cam, world, R);
  const auto e = align::estimatePhotometric(gridDigest(frames), allFrames(R), cam);
  ASSERT_TRUE(e) << e.reason();
  const std::vector<glm::vec3> ones(R.size(), glm::vec3(1.0f));
  const double gain_error = worstGainError(e->model.gains, ones);
  const double corner_error = cornerVignettingError(cam, e->model.vignetting, {});
  std::printf("clean: gains within %.3f %%, corner within %.3f %%\n", 100 * gain_error,
              100 * corner_error);
  // Measured 2026-12-22: gains within 0.19 %, the corners within 0.26 %.
  constexpr double kCleanTolerance = 0.01;
  EXPECT_LE(gain_error, kCleanTolerance);
  EXPECT_LE(corner_error, kCleanTolerance);
}

TEST(PhotometricEstimate, ReportsWhyItCannotEstimate) {
  const CameraModel cam = defaultPinhole();
  const Rgba8Image world = sim::proceduralWorld(512);
  constexpr float d = 3.14159265f / 180.0f;
  // Two frames looking opposite ways share nothing.
  const std::vector<glm::mat3> R = {test::rotationFromYawPitchRoll(0, 0, 0),
                                    test::rotationFromYawPitchRoll(180 * d, 0, 0)};
  const FrameStack frames = test::framesOf(cam, world, R);
  const auto apart = align::estimatePhotometric(gridDigest(frames), allFrames(R), cam);
  ASSERT_FALSE(apart);
  EXPECT_NE(apart.reason().find("no overlapping frames"), std::string::npos) << apart.reason();
  const auto one = align::estimatePhotometric(gridDigest(frames), allFrames({R[0]}), cam);
  ASSERT_FALSE(one);
  EXPECT_NE(one.reason().find("fewer than two"), std::string::npos) << one.reason();
  const auto no_grids = align::estimatePhotometric(align::digestFrames(frames), allFrames(R), cam);
  ASSERT_FALSE(no_grids);
  EXPECT_NE(no_grids.reason().find("no photometric grids"), std::string::npos);
}

TEST(PhotometricEstimate, GridLeavesClippedChannelsOut) {
  FrameStack frames;
  frames.width = 16;
  frames.height = 8;
  frames.ts = {0.0};
  frames.rgba.assign(frames.frameBytes(), 100);
  frames.rgba[(3 * 16 + 12) * 4 + 1] = 255;  // one clipped green pixel in block (1, 0)
  const align::FrameDigest d = gridDigest(frames);
  ASSERT_EQ(d.photometric_grid.size(), 1u);
  ASSERT_EQ(d.photometric_grid[0].size(), 2u * 1u * 3u);
  EXPECT_FLOAT_EQ(d.photometric_grid[0][0], 100.0f);
  EXPECT_FLOAT_EQ(d.photometric_grid[0][3], 100.0f);  // red and blue are not clipped there
  EXPECT_TRUE(std::isnan(d.photometric_grid[0][4]));
  EXPECT_FLOAT_EQ(d.photometric_grid[0][5], 100.0f);
}

/// A pair's samples at random (seeded): both directions, each with a random subset of its
/// channels, log levels and radii as the grids give them; and parameters near a solution.
struct RandomPair {
  std::vector<align::detail::PhotometricSample> samples;
  double gi[3], gj[3], v[3];
};

RandomPair randomPair(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  RandomPair p;
  constexpr int kSamples = 48;
  for (int k = 0; k < kSamples; ++k) {
    align::detail::PhotometricSample s;
    s.i = k % 3 == 0 ? 8 : 5;  // both directions, in no particular order
    s.j = s.i == 8 ? 5 : 8;
    for (int c = 0; c < 3; ++c) {
      s.log_i[c] = std::log(120.0) + 0.1 * normal(rng);
      s.log_j[c] = std::log(120.0) + 0.1 * normal(rng);
    }
    s.s_i = 2.0 * unit(rng);
    s.s_j = 2.0 * unit(rng);
    s.channels = std::uint8_t(1 + rng() % 7);
    p.samples.push_back(s);
  }
  for (int k = 0; k < 3; ++k) {
    p.gi[k] = 0.05 * normal(rng);
    p.gj[k] = 0.05 * normal(rng);
    p.v[k] = 0.05 * normal(rng);
  }
  return p;
}

/// Central differences of step kStep on residuals that are smooth (C1 across the Huber scale)
/// agree with an exact Jacobian to about 1e-9 (measured 2026-12-25: at most 1e-8).
constexpr double kStep = 1e-7, kMaxJacobianError = 1e-6;

/// The worst difference between pairSampleResiduals<G>'s Jacobian and central differences of
/// its residuals, relative to max(1, |derivative|).
template <int G>
double worstJacobianError(RandomPair p, double huber) {
  const std::size_t rows = 3 * p.samples.size();
  const int cols[3] = {G, G, 3};
  double* params[3] = {p.gi, p.gj, p.v};
  std::vector<double> residuals(rows), plus(rows), minus(rows);
  std::vector<double> J[3] = {std::vector<double>(rows * G), std::vector<double>(rows * G),
                              std::vector<double>(rows * 3)};
  double* jacobians[3] = {J[0].data(), J[1].data(), J[2].data()};
  EXPECT_TRUE(
      align::detail::pairSampleResiduals<G>(p.samples, params, huber, residuals.data(), jacobians));
  double worst = 0;
  for (int b = 0; b < 3; ++b)
    for (int q = 0; q < cols[b]; ++q) {
      const double x = params[b][q];
      params[b][q] = x + kStep;
      align::detail::pairSampleResiduals<G>(p.samples, params, huber, plus.data(), nullptr);
      params[b][q] = x - kStep;
      align::detail::pairSampleResiduals<G>(p.samples, params, huber, minus.data(), nullptr);
      params[b][q] = x;
      for (std::size_t r = 0; r < rows; ++r) {
        const double numeric = (plus[r] - minus[r]) / (2 * kStep);
        const double exact = J[b][r * std::size_t(cols[b]) + std::size_t(q)];
        worst = std::max(worst, std::abs(numeric - exact) / std::max(1.0, std::abs(exact)));
      }
    }
  return worst;
}

// The solver sees a pair's samples as one residual block with its own Huber scaling: its
// Jacobian must be the scaling's, inside the Huber scale (every sample), across it (the
// default 5 % on these residuals) and far beyond it (every sample robust).
TEST(PhotometricResiduals, PairJacobianMatchesCentralDifferences) {
  for (const double huber : {1e3, 0.05, 1e-4}) {
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
      EXPECT_LE(worstJacobianError<1>(randomPair(seed), huber), kMaxJacobianError)
          << "grey gains, huber " << huber << ", seed " << seed;
      EXPECT_LE(worstJacobianError<3>(randomPair(seed), huber), kMaxJacobianError)
          << "per channel, huber " << huber << ", seed " << seed;
    }
  }
}

// The scaled residuals' squares sum to Huber's rho of each sample's squared norm, the cost that
// a ceres::HuberLoss on a block per sample gives; a sample's channels left out add nothing.
TEST(PhotometricResiduals, SquaresSumToHubersCostPerSample) {
  constexpr double kHuber = 0.05, kCostTolerance = 1e-15;
  align::detail::PhotometricSample inside, beyond, dropped;
  inside.channels = beyond.channels = 0b111;
  dropped.channels = 0b101;
  inside.j = beyond.j = dropped.j = 1;
  for (int c = 0; c < 3; ++c) {
    inside.log_i[c] = 0.01;  // |r| = 0.01 sqrt(3), inside the scale
    beyond.log_i[c] = 0.2;   // |r| = 0.2 sqrt(3), beyond it
    dropped.log_i[c] = c == 1 ? 10.0 : 0.02;
  }
  const double zero[3] = {0.0, 0.0, 0.0};
  const double* params[3] = {zero, zero, zero};
  const auto cost = [&](const align::detail::PhotometricSample& s) {
    double r[3];
    EXPECT_TRUE(align::detail::pairSampleResiduals<1>({&s, 1}, params, kHuber, r, nullptr));
    return r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  };
  const auto rho = [&](double sq) {
    return sq <= kHuber * kHuber ? sq : 2.0 * kHuber * std::sqrt(sq) - kHuber * kHuber;
  };
  EXPECT_NEAR(cost(inside), rho(3 * 0.01 * 0.01), kCostTolerance);
  EXPECT_NEAR(cost(beyond), rho(3 * 0.2 * 0.2), kCostTolerance);
  EXPECT_NEAR(cost(dropped), rho(2 * 0.02 * 0.02), kCostTolerance);
  EXPECT_LT(cost(beyond), 3 * 0.2 * 0.2);
}

/// A world to synthesise the issue's frames from.
struct ExposureWorld {
  const char* name;  ///< the test's suffix, and the folder of its figures
  const char* file;  ///< under the data folder
  /// Whether the issue's >= 42 dB is asked against the world itself (see kExposureWorlds).
  bool issue_world;
};

/// Blue Marble is the world whose clean frames give the issue's figure for them (46.57 dB here
/// against the issue's 46.7; Jordan Pond gives 35.96, the hotel room 37.23, measured
/// 2026-12-22), so the issue's targets are asked of it as written. Jordan Pond, the
/// registration's world, holds detail finer than the frames' pixels at 2048 wide
/// (docs/rendering.md#resolution): its clean frames reach only 35.96 dB against it, so there
/// the 42 dB is asked against the clean frames' own panorama, what compensation can restore.
const ExposureWorld kExposureWorlds[] = {
    {"BlueMarble", "worlds/earth_bluemarble_2700x1350.jpg", true},
    {"JordanPond", "worlds/jordan_pond_4096x2048.jpg", false}};

/// The issue's workload: synth frames of Vicon set 8 at 10 Hz (supersample 4, as `synth`
/// makes them), rendered with the Vicon rotations at 2048 x 1024 (feather, the default
/// prefilter), PSNR against the area-resized world after one gain per channel.
class Set8Exposure : public ::testing::TestWithParam<ExposureWorld> {
 protected:
  struct Rendered {
    double psnr_off_db = 0, psnr_auto_db = 0;  ///< against the world
    align::PhotometricEstimate estimate;
    Rgba8Image off, on;  ///< the panoramas without and with compensation
  };

  void SetUp() override {
    UKFPANO_REQUIRE_GPU();
    world_path_ = test::dataDir() / GetParam().file;
    UKFPANO_REQUIRE_DATA(world_path_);
    UKFPANO_REQUIRE_DATA(test::viconFile(8));
  }

  void makeFrames() {
    world_ = media::readImage(world_path_);
    world_small_ = media::resizeArea(world_, 2048, 1024);
    log_ = io::loadVicon(test::viconFile(8)).rotations;
    sim::SynthJob job;
    job.camera = cam_;
    job.world = &world_;
    job.supersample = 4;
    sim::addFramesAlong(job, log_, 10.0, 0.0);
    clean_ = sim::GpuSynthesizer(*gpuContext()).render(job);
  }

  Rendered renderBoth(const FrameStack& frames) {
    Rendered r;
    align::DigestOptions o;
    o.time_offset_levels = false;
    o.features.clear();
    o.photometric_grid = true;
    const align::FrameDigest digest = align::digestFrames(frames, o);
    auto e = align::estimatePhotometric(digest, render::matchFrames(frames.ts, log_, 0.0), cam_);
    EXPECT_TRUE(e) << e.reason();
    if (!e) return r;
    r.estimate = *e;
    FrameStack sharpened = frames;
    sharpenFrames(sharpened, kDefaultSharpen);
    GpuRenderer gpu(*gpuContext());
    StitchOptions so{.pano = {2048, 1024}, .blend = Blend::kFeather, .time_offset_s = 0.0};
    r.off = stitch(gpu, sharpened, cam_, log_, so);
    so.photometric = r.estimate.model;
    r.on = stitch(gpu, sharpened, cam_, log_, so);
    r.psnr_off_db = test::psnrGainFitted(r.off, world_small_);
    r.psnr_auto_db = test::psnrGainFitted(r.on, world_small_);
    return r;
  }

  /// With UKFPANO_EXPOSURE_FIGURES=DIR: a crop of each panorama around a seam of the set
  /// (docs/rendering.md's figures).
  /// `first` and `second` name r.off and r.on in the file names.
  static void writeFigures(const std::string& name, const Rendered& r,
                           const std::string& first = "off", const std::string& second = "auto") {
    const char* dir = std::getenv("UKFPANO_EXPOSURE_FIGURES");
    if (!dir || !*dir) return;
    const std::filesystem::path d = std::filesystem::path(dir) / GetParam().name;
    std::filesystem::create_directories(d);
    constexpr int kX = 1040, kY = 290, kW = 384, kH = 192;
    media::writeImage(d / (name + "_" + first + ".png"), media::crop(r.off, kX, kY, kW, kH));
    media::writeImage(d / (name + "_" + second + ".png"), media::crop(r.on, kX, kY, kW, kH));
  }

  CameraModel cam_ = defaultPinhole();
  std::filesystem::path world_path_;
  Rgba8Image world_, world_small_;
  RotationLog log_;
  FrameStack clean_;
};

/// The issue's targets: >= 42 dB compensated, the clean frames within 0.2 dB of no
/// compensation. On every world the compensated panorama is asked to reach 42 dB against the
/// clean frames' panorama and to stay within 0.2 dB of the clean frames' figure against the
/// world; on the issue's world (kExposureWorlds) also 42 dB against the world. Measured
/// 2026-12-22: Blue Marble 46.51 dB against the world (clean 46.57), 56.98 against the clean
/// panorama; Jordan Pond 35.85 (clean 35.96) and 50.98.
constexpr double kMinCompensatedPsnrDb = 42.0, kMaxCleanPsnrChangeDb = 0.2;

TEST_P(Set8Exposure, TenHertzGainsAndVignettingMeetTheTargets) {
  makeFrames();
  const Rendered clean = renderBoth(clean_);
  writeFigures("exposure_clean", clean);
  FrameStack dim = clean_;
  const PhotometricModel truth{.gains = sim::logNormalGains(dim.count(), 0.15, 1),
                               .vignetting = {-0.35f, 0.0f, 0.0f}};
  sim::applyPhotometric(dim, cam_, truth);
  const Rendered perturbed = renderBoth(dim);
  writeFigures("exposure_perturbed", perturbed);
  const double restored_db = test::psnrGainFitted(perturbed.on, clean.off);
  const double unrestored_db = test::psnrGainFitted(perturbed.off, clean.off);
  float lo = 10, hi = 0;
  for (const glm::vec3& g : truth.gains) lo = std::min(lo, g.r), hi = std::max(hi, g.r);
  const double gain_error = worstGainError(perturbed.estimate.model.gains, truth.gains);
  const double corner_error =
      cornerVignettingError(cam_, perturbed.estimate.model.vignetting, truth.vignetting);
  std::printf(
      "%s, set 8, 10 Hz, %zu frames, gains %.3f-%.3f: against the world clean %.2f dB off, %.2f dB "
      "auto; perturbed %.2f dB off, %.2f dB auto; against the clean panorama perturbed %.2f dB "
      "off, %.2f dB auto; gains within %.2f %%, corners within %.2f %%; estimate %.2f s (%zu "
      "pairs, %zu samples)\n",
      GetParam().name, dim.count(), double(lo), double(hi), clean.psnr_off_db, clean.psnr_auto_db,
      perturbed.psnr_off_db, perturbed.psnr_auto_db, unrestored_db, restored_db, 100 * gain_error,
      100 * corner_error, perturbed.estimate.report.solve_s, perturbed.estimate.report.pairs,
      perturbed.estimate.report.samples);
  EXPECT_GE(restored_db, kMinCompensatedPsnrDb);
  if (GetParam().issue_world) {
    EXPECT_GE(perturbed.psnr_auto_db, kMinCompensatedPsnrDb);
  }
  EXPECT_GE(perturbed.psnr_auto_db, clean.psnr_off_db - kMaxCleanPsnrChangeDb);
  EXPECT_LE(gain_error, kMaxGainError);
  EXPECT_LE(corner_error, kMaxCornerVignettingError);
  EXPECT_LE(std::abs(clean.psnr_auto_db - clean.psnr_off_db), kMaxCleanPsnrChangeDb);
  test::expectNoValidationMessages();
}

/// The issue's multi-band targets, on the same frames, uncompensated (--exposure off), PSNR
/// against the world as above: better than feather on the perturbed frames, and within 0.5 dB
/// of feather on the clean ones (measured 2026-12-22: Blue Marble perturbed 34.36 dB against
/// 34.06, clean 46.42 against 46.57; Jordan Pond perturbed 29.10 against 28.67, clean 35.96
/// against 35.96).
constexpr double kMaxMultibandCleanLossDb = 0.5;

TEST_P(Set8Exposure, MultibandMeetsTheTargetsAgainstFeather) {
  makeFrames();
  FrameStack dim = clean_;
  sim::applyPhotometric(
      dim, cam_,
      {.gains = sim::logNormalGains(dim.count(), 0.15, 1), .vignetting = {-0.35f, 0.0f, 0.0f}});
  GpuRenderer gpu(*gpuContext());
  double psnr[2][2] = {};  // [clean, perturbed][feather, multiband]
  for (int set = 0; set < 2; ++set) {
    FrameStack sharpened = set == 0 ? clean_ : dim;
    sharpenFrames(sharpened, kDefaultSharpen);
    Rendered r;
    for (int b = 0; b < 2; ++b) {
      const StitchOptions so{.pano = {2048, 1024},
                             .blend = b == 0 ? Blend::kFeather : Blend::kMultiband,
                             .time_offset_s = 0.0};
      (b == 0 ? r.off : r.on) = stitch(gpu, sharpened, cam_, log_, so);
      psnr[set][b] = test::psnrGainFitted(b == 0 ? r.off : r.on, world_small_);
    }
    writeFigures(set == 0 ? "multiband_clean" : "multiband_perturbed", r, "feather", "multiband");
  }
  std::printf(
      "%s, set 8, 10 Hz, %zu frames, --exposure off, against the world: clean feather %.2f dB, "
      "multiband %.2f dB; perturbed feather %.2f dB, multiband %.2f dB\n",
      GetParam().name, dim.count(), psnr[0][0], psnr[0][1], psnr[1][0], psnr[1][1]);
  EXPECT_GE(psnr[0][1], psnr[0][0] - kMaxMultibandCleanLossDb);
  EXPECT_GT(psnr[1][1], psnr[1][0]);
  test::expectNoValidationMessages();
}

INSTANTIATE_TEST_SUITE_P(Worlds, Set8Exposure, ::testing::ValuesIn(kExposureWorlds),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace ukfpano
