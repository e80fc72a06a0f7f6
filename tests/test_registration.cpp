// Image registration: the rotation RANSAC on exact rays, the joint refinement on frames of the
// built-in world with a perturbed prior, what happens without texture or with rays that fit
// no rotation, bad inputs. The accuracy targets on Vicon set 8: test_registration_set8.cpp.
#include <cmath>
#include <random>

#include "render_support.hpp"
#include "ukfpano/align/detail/ray_residuals.hpp"
#include "ukfpano/align/detail/rotation_ransac.hpp"
#include "ukfpano/align/frame_agreement.hpp"
#include "ukfpano/align/registration.hpp"
#include "ukfpano/align/time_offset.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/interpolation.hpp"
#include "ukfpano/render/frame_rotations.hpp"
#include "ukfpano/render/vulkan_error.hpp"

namespace ukfpano::test {
namespace {

using align::refineRotations;
using align::RegistrationOptions;
using align::detail::fitRotation;
using align::detail::fitRotationRansac;
using align::detail::Rays;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// Rotation error of a fit on exact rays: SVD round-off.
constexpr double kExactFitRad = 1e-9;

Rays randomRays(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Rays r;
  for (int k = 0; k < n; ++k) {
    const double z = g(rng), y = g(rng), x = 1.0 + std::abs(g(rng));  // see test::draw3
    r.push_back(Vec3(x, y, z).normalized());
  }
  return r;
}

TEST(RotationRansac, RecoversRotationsIncludingIdentityTinyAndHalfTurns) {
  const Rays a = randomRays(200, 3);
  for (const Mat3& R : {Mat3(Mat3::Identity()), Mat3(Eigen::AngleAxisd(1e-8, Vec3::UnitZ())),
                        Mat3(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized())),
                        Mat3(Eigen::AngleAxisd(M_PI, Vec3::UnitY()))}) {
    Rays b;
    for (const Vec3& r : a) b.push_back(R * r);
    // 40 % outliers: rays off by 6 deg (the inlier threshold is 0.4 deg).
    for (int k = 0; k < 80; ++k)
      b[std::size_t(k)] =
          R * expMap(0.1 * a[std::size_t(k)].cross(Vec3::UnitZ()).normalized()) * a[std::size_t(k)];
    const auto fit = fitRotationRansac(a, b, 2.0 / 277.0, 300, 1);
    ASSERT_TRUE(fit);
    EXPECT_LT(Eigen::AngleAxisd(fit->R_j_i * R.transpose()).angle(), kExactFitRad);
    EXPECT_EQ(fit->inliers.size(), 120u);
  }
}

TEST(RotationRansac, RefusesDegenerateRays) {
  const Rays same(10, Vec3::UnitX());
  EXPECT_FALSE(fitRotation(same, same, {0, 1}));
  EXPECT_FALSE(fitRotationRansac(same, same, 0.01, 50, 1));
}

/// Central differences of step kRayStep (rad) on the smooth ray residuals (C1 across the
/// Huber scale) err by their round-off, about 1e-16 of residuals up to some 700 px over the
/// step, and by their truncation, largest for robust matches with small residuals (the
/// scaling's third derivative grows as |r|^-2.5): measured 2026-12-25 at most 9e-8 of the
/// Jacobian's largest entry here.
constexpr double kRayStep = 3e-7, kMaxRayJacobianError = 1e-6;

/// The worst difference between pairRayResiduals' Jacobian at corrections (d_i, d_j) and
/// central differences of its residuals, relative to the Jacobian's largest entry (at least 1).
double worstRayJacobianError(const std::vector<align::detail::RayMatch>& matches, Vec3 d_i,
                             Vec3 d_j, double huber_px) {
  constexpr double kFocalPx = 277.1;
  const std::size_t rows = 3 * matches.size();
  std::vector<double> residuals(rows), plus(rows), minus(rows), J_i(rows * 3), J_j(rows * 3);
  double* jacobians[2] = {J_i.data(), J_j.data()};
  align::detail::pairRayResiduals(matches, d_i.data(), d_j.data(), kFocalPx, huber_px,
                                  residuals.data(), jacobians);
  double scale = 1.0, worst = 0.0;
  for (const std::vector<double>* J : {&J_i, &J_j})
    for (const double x : *J) scale = std::max(scale, std::abs(x));
  for (int side = 0; side < 2; ++side)
    for (int q = 0; q < 3; ++q) {
      Vec3& d = side == 0 ? d_i : d_j;
      const double x = d[q];
      d[q] = x + kRayStep;
      align::detail::pairRayResiduals(matches, d_i.data(), d_j.data(), kFocalPx, huber_px,
                                      plus.data(), nullptr);
      d[q] = x - kRayStep;
      align::detail::pairRayResiduals(matches, d_i.data(), d_j.data(), kFocalPx, huber_px,
                                      minus.data(), nullptr);
      d[q] = x;
      for (std::size_t r = 0; r < rows; ++r) {
        const double numeric = (plus[r] - minus[r]) / (2 * kRayStep);
        worst = std::max(worst, std::abs(numeric - jacobians[side][r * 3 + std::size_t(q)]));
      }
    }
  return worst / scale;
}

// The solve's ray residuals come a pair to a block with their own Jacobian: it must be the
// derivative of the residuals at no correction, a tiny one, a large one and near a half turn,
// inside the Huber scale (every match), across it (the default 1 px on these residuals) and
// far beyond it.
TEST(RayResiduals, PairJacobianMatchesCentralDifferences) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  const Rays u = randomRays(40, 4);
  std::vector<align::detail::RayMatch> matches;
  for (const Vec3& ray : u) {
    align::detail::RayMatch m;
    m.i = 2;
    m.j = 7;
    m.u = ray;
    // v a few pixels' angle off u: residuals of a few pixels at f 277. (One draw a
    // statement: the order of a call's arguments is unspecified.)
    const double x = g(rng), y = g(rng), z = g(rng);
    m.v = expMap(Vec3(x, y, z) * (2.0 / 277.1)) * ray;
    m.weight = 0.5 + std::abs(g(rng));
    matches.push_back(m);
  }
  const std::pair<Vec3, Vec3> corrections[] = {{Vec3::Zero(), Vec3::Zero()},
                                               {Vec3(1e-8, -2e-8, 0.5e-8), Vec3(-1e-8, 0, 3e-8)},
                                               {Vec3(0.02, -0.01, 0.03), Vec3(-0.015, 0.02, 0.01)},
                                               {Vec3(0.0, 0.0, 3.1), Vec3(1.5, -0.5, 0.2)}};
  for (const auto& [d_i, d_j] : corrections)
    for (const double huber_px : {1e3, 1.0, 1e-3})
      EXPECT_LE(worstRayJacobianError(matches, d_i, d_j, huber_px), kMaxRayJacobianError)
          << "d_i " << d_i.transpose() << ", d_j " << d_j.transpose() << ", huber " << huber_px;
}

TEST(GaugeFreeErrors, RemovesOneGlobalRotationAndNothingElse) {
  const Quat G(Eigen::AngleAxisd(2.0, Vec3(0.2, -0.5, 1).normalized()));
  std::vector<Quat> truth, estimate;
  for (int k = 0; k < 20; ++k) {
    truth.push_back(Quat(Eigen::AngleAxisd(0.3 * k, Vec3::UnitZ())));
    estimate.push_back(k % 2 ? Quat(-(G * truth.back()).coeffs()) : G * truth.back());  // q vs -q
  }
  const GaugeFreeErrors e = gaugeFreeErrors(estimate, truth);
  EXPECT_LT(e.max_deg, 1e-6);
  EXPECT_LT(angleBetween(e.q_estimate_truth, G), 1e-9);
  estimate[5] = Quat(Eigen::AngleAxisd(0.01, Vec3::UnitX())) * estimate[5];
  EXPECT_NEAR(gaugeFreeErrors(estimate, truth).max_deg, 0.01 / kDeg, 0.01 / kDeg * 0.1);
}

/// A pan of 150 deg with a nod, 100 Hz, and frames of `world` along it at rate_hz.
struct PanScene {
  RotationLog truth;
  FrameStack frames;
};

PanScene panScene(const Rgba8Image& world, double rate_hz = 5.0) {
  PanScene s;
  for (int i = 0; i <= 1200; ++i) {
    const double t = 0.01 * i;
    s.truth.t.push_back(t);
    s.truth.q_world_body.push_back(Quat(Eigen::AngleAxisd(0.22 * t, Vec3::UnitZ()) *
                                        Eigen::AngleAxisd(0.15 * std::sin(t), Vec3::UnitY())));
    s.truth.valid.push_back(true);
  }
  sim::SynthJob job;
  job.camera = render::defaultPinhole();
  job.world = &world;
  job.supersample = 2;
  sim::addFramesAlong(job, s.truth, rate_hz, 0.0);
  s.frames = sim::synthesizeCpu(job);
  return s;
}

/// A few frames of a small world: enough for the checks that refuse before any matching.
PanScene smallScene() { return panScene(sim::proceduralWorld(512), 0.5); }

/// The truth turned by a smooth drift (up to ~1.5 deg) plus 0.3 deg of jitter per sample: what
/// a UKF gets wrong, consecutive frames disagreeing.
RotationLog perturbed(const RotationLog& truth, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 0.3 * kDeg);
  RotationLog p = truth;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double t = p.t[i];
    const Vec3 drift = kDeg * Vec3(std::sin(0.5 * t), std::cos(0.3 * t), 0.1 * t);
    const Vec3 jitter = i % 10 == 0 ? test::draw3(g, rng) : Vec3::Zero();
    p.q_world_body[i] = expMap(drift + jitter) * truth.q_world_body[i];
  }
  return p;
}

/// Errors at the frames' times, gauge-free.
GaugeFreeErrors frameErrors(const align::Registration& r, const RotationLog& truth,
                            const RotationLog* instead = nullptr) {
  std::vector<Quat> est, tru;
  for (std::size_t k = 0; k < r.frame_times.size(); ++k) {
    tru.push_back(*interpolateRotation(truth, r.frame_times[k], 0.1));
    est.push_back(instead ? *interpolateRotation(*instead, r.frame_times[k], 0.1)
                          : r.q_world_cam[k]);
  }
  return gaugeFreeErrors(est, tru);
}

const Rgba8Image& builtInWorld() {
  static const Rgba8Image world = sim::proceduralWorld(4096);
  return world;
}

/// Measured 2026-12-15 (procedural world, 61 frames): 0.031 / 0.080 deg from a prior of
/// 1.16 / 2.25 deg; bounds 1.5x.
constexpr double kPanMeanDeg = 0.045, kPanMaxDeg = 0.12;

TEST(Registration, RefinesAPerturbedPriorOnTheBuiltInWorld) {
  const PanScene s = panScene(builtInWorld());
  const RotationLog prior = perturbed(s.truth, 5);
  const auto r = refineRotations(s.frames, render::defaultPinhole(), prior, 0.0);
  ASSERT_TRUE(r.ok()) << r.reason();
  EXPECT_EQ(r->report.frames, s.frames.count());
  EXPECT_EQ(r->report.frames_linked, s.frames.count()) << r->report.summary();
  EXPECT_TRUE(r->report.inconsistent_spans.empty());
  EXPECT_LT(r->report.residual_rms_px_after, r->report.residual_rms_px_before);
  const GaugeFreeErrors before = frameErrors(*r, s.truth, &prior);
  const GaugeFreeErrors after = frameErrors(*r, s.truth);
  std::printf("pan: prior %.3f/%.3f deg, refined %.4f/%.4f deg\n%s\n", before.mean_deg,
              before.max_deg, after.mean_deg, after.max_deg, r->report.summary().c_str());
  EXPECT_LT(after.mean_deg, kPanMeanDeg);
  EXPECT_LT(after.max_deg, kPanMaxDeg);
  // The dense log: on the prior's times, and at a frame's time it is that frame's rotation.
  ASSERT_EQ(r->rotations.size(), prior.size());
  const std::size_t k = r->frame_times.size() / 2;
  const Quat dense = *interpolateRotation(r->rotations, r->frame_times[k], 0.1);
  EXPECT_LT(angleBetween(dense, r->q_world_cam[k]) / kDeg, 1e-3);
}

/// The seam check: the true rotations make frames 10 apart agree far better than rotations
/// off by the UKF's typical error, and a frame compared with its own copy agrees.
/// Measured 2026-12-15 (procedural world, 5 Hz): truth 42.8 dB, perturbed 23.0 dB. A frame
/// against its own copy differs only by the float round trip ray -> pixel (~1e-6 grey levels).
constexpr double kTruthAgreementMinDb = 38.0, kAgreementGainDb = 12.0;
constexpr double kSelfAbsDiffMax = 1e-3, kSelfPsnrMinDb = 100.0;

TEST(FrameAgreement, TrueRotationsAgreeBetterThanPerturbedOnes) {
  const PanScene s = panScene(builtInWorld());
  const render::CameraModel cam = render::defaultPinhole();
  const auto truth =
      align::frameAgreement(s.frames, cam, render::matchFrames(s.frames.ts, s.truth, 0.0));
  const auto prior = align::frameAgreement(
      s.frames, cam, render::matchFrames(s.frames.ts, perturbed(s.truth, 5), 0.0));
  ASSERT_TRUE(truth && prior);
  std::printf("agreement: truth %.1f dB (%zu pairs, %.0f %% overlap), perturbed %.1f dB\n",
              truth->psnr_db, truth->pairs, 100 * truth->mean_overlap, prior->psnr_db);
  EXPECT_EQ(truth->pairs, s.frames.count() - align::FrameAgreementOptions{}.gap);
  EXPECT_GT(truth->psnr_db, kTruthAgreementMinDb);
  EXPECT_GT(truth->psnr_db, prior->psnr_db + kAgreementGainDb);
  EXPECT_LT(truth->mean_abs_diff, prior->mean_abs_diff);

  // Gap 1 with every frame given the same rotation and the same pixels: identical.
  FrameStack twice = s.frames;
  twice.ts = {0.0, 1.0};
  twice.rgba.resize(2 * twice.frameBytes());
  std::copy(twice.frame(0), twice.frame(0) + twice.frameBytes(), twice.frame(1));
  render::MatchedFrames same{{0, 1}, {glm::mat3(1.0f), glm::mat3(1.0f)}};
  const auto self = align::frameAgreement(twice, cam, same, {.gap = 1});
  ASSERT_TRUE(self);
  EXPECT_LT(self->mean_abs_diff, kSelfAbsDiffMax);
  EXPECT_GT(self->psnr_db, kSelfPsnrMinDb);
}

TEST(FrameAgreement, NoOverlappingPairIsNoFigure) {
  const PanScene s = smallScene();
  const render::CameraModel cam = render::defaultPinhole();
  // Frames turned half a turn apart share no ray.
  render::MatchedFrames apart{{0, 1}, {glm::mat3(1.0f), render::toMat3(Quat(0, 0, 0, 1))}};
  EXPECT_FALSE(align::frameAgreement(s.frames, cam, apart, {.gap = 1}));
  EXPECT_FALSE(align::frameAgreement(s.frames, cam, render::matchFrames(s.frames.ts, s.truth, 0.0),
                                     {.gap = s.frames.count()}));
}

TEST(Registration, IsDeterministicForAnyThreadCount) {
  const PanScene s = panScene(builtInWorld(), 2.0);
  const RotationLog prior = perturbed(s.truth, 6);
  RegistrationOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const auto a = refineRotations(s.frames, render::defaultPinhole(), prior, 0.0, {}, one);
  const auto b = refineRotations(s.frames, render::defaultPinhole(), prior, 0.0, {}, two);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->report.matches_used, b->report.matches_used);
  for (std::size_t k = 0; k < a->q_world_cam.size(); ++k)
    EXPECT_EQ(a->q_world_cam[k].coeffs(), b->q_world_cam[k].coeffs()) << "frame " << k;
}

TEST(Registration, TexturelessWorldLeavesEveryFrameOnThePriorAndSaysSo) {
  Rgba8Image grey(512, 256);
  for (std::size_t i = 0; i < grey.pixels.size(); ++i) grey.pixels[i] = i % 4 == 3 ? 255 : 128;
  const PanScene s = panScene(grey, 2.0);
  const RotationLog prior = perturbed(s.truth, 7);
  const auto r = refineRotations(s.frames, render::defaultPinhole(), prior, 0.0);
  ASSERT_TRUE(r.ok()) << r.reason();
  EXPECT_EQ(r->report.frames_linked, 0u);
  ASSERT_EQ(r->report.unlinked.size(), s.frames.count());
  for (const align::UnlinkedFrame& u : r->report.unlinked)
    EXPECT_EQ(u.reason, align::UnlinkedReason::kNoFeatures);
  EXPECT_NE(r->report.summary().find("left on the prior"), std::string::npos)
      << r->report.summary();
  for (std::size_t i = 0; i < prior.size(); ++i)
    ASSERT_LT(angleBetween(r->rotations.q_world_body[i], prior.q_world_body[i]), tol::kRoundOff);
}

/// Frames zoomed a little more each time (the image of a flat scene the camera flies towards):
/// many matches, no rotation fits them.
TEST(Registration, ZoomingFramesAreReportedAsRotationInconsistent) {
  RotationLog still;
  for (int i = 0; i <= 500; ++i) {
    still.t.push_back(0.01 * i);
    still.q_world_body.push_back(Quat(Eigen::AngleAxisd(0.5, Vec3::UnitZ())));
    still.valid.push_back(true);
  }
  FrameStack frames;
  for (int k = 0; k < 20; ++k) {
    sim::SynthJob job;  // the focal length grows 3 % per frame
    job.camera = render::defaultPinhole();
    job.camera.fx = job.camera.fy = float(render::defaultPinhole().fx * std::pow(1.03, k));
    job.world = &builtInWorld();
    job.supersample = 2;
    job.R_world_cam = {render::toMat3(still.q_world_body.front())};
    job.ts = {0.2 * k};
    const FrameStack f = sim::synthesizeCpu(job);
    frames.width = f.width;
    frames.height = f.height;
    frames.ts.push_back(f.ts[0]);
    frames.rgba.insert(frames.rgba.end(), f.rgba.begin(), f.rgba.end());
  }
  const auto r = refineRotations(frames, render::defaultPinhole(), still, 0.0);
  ASSERT_TRUE(r.ok()) << r.reason();
  EXPECT_GT(r->report.pairs_inconsistent, 0u) << r->report.summary();
  ASSERT_FALSE(r->report.inconsistent_spans.empty()) << r->report.summary();
  std::size_t in_spans = 0;
  for (const align::InconsistentSpan& sp : r->report.inconsistent_spans) in_spans += sp.frames;
  EXPECT_GE(in_spans, 10u) << r->report.summary();
  const FrameStack kept = align::withoutInconsistentSpans(frames, r->report);  // --parallax drop
  ASSERT_EQ(kept.count(), frames.count() - in_spans);
  ASSERT_EQ(kept.rgba.size(), kept.count() * frames.frameBytes());
  for (const align::InconsistentSpan& sp : r->report.inconsistent_spans)
    for (double t : kept.ts)
      EXPECT_FALSE(t >= frames.ts[sp.first_frame] &&
                   t <= frames.ts[sp.first_frame + sp.frames - 1]);
}

TEST(Registration, RefusesACameraModelForAnotherFrameSize) {
  const PanScene s = smallScene();
  render::CameraModel wrong = render::defaultPinhole();
  wrong.width = 640;
  const auto r = refineRotations(s.frames, wrong, s.truth, 0.0);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.reason().find("640 x 240"), std::string::npos) << r.reason();
}

TEST(Registration, RefusesAPriorThatDoesNotCoverTheFrames) {
  const PanScene s = smallScene();
  const auto r = refineRotations(s.frames, render::defaultPinhole(), s.truth, 100.0);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.reason().find("cover 0 of"), std::string::npos) << r.reason();
}

}  // namespace
}  // namespace ukfpano::test
