// Lens self-calibration in registration: frames of the Jordan Pond world through a known
// fisheye and a known pinhole with radial distortion (tests/lens_frames.hpp), a perturbed prior;
// the focal length and k1 estimated with the rotations, from the camera model's focal and from
// one 30 % off; motion that does not constrain the focal length refused; and `ukfpano refine
// --calibrate-lens` writing a lens file that OpenCV reads back.
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include "cli_support.hpp"
#include "lens_frames.hpp"
#include "test_support.hpp"
#include "ukfpano/align/registration.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/interpolation.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/media/lens_file.hpp"

namespace ukfpano::test {
namespace {

using align::LensFamily;
using align::refineRotations;
using align::RegistrationOptions;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// The target: the focal length within 1 % of the truth.
constexpr double kMaxFocalError = 0.01;
/// k1 within this of the truth (absolute; fisheye k1 -0.02 changes the edge radius by 3.4 %,
/// radtan k1 -0.08 the corner radius by 8 %).
constexpr double kMaxK1Error = 0.005;
/// The calibrated rotations against those through the true lens (deg): the mean and max errors
/// at most this much larger. Measured 2026-12-15: fisheye 0.018/0.032 against 0.009/0.018
/// (ORB), radtan with SIFT 0.013/0.023 against 0.013/0.024.
struct RotationExcess {
  double mean_deg = 0, max_deg = 0;
};
constexpr RotationExcess kAsGoodAsTheTrueLens{0.012, 0.025};
/// ORB's keypoints through the radtan lens bias the focal length by -0.11 % (SIFT's +0.007 %),
/// and the rotations with it: measured 0.050/0.099 deg against 0.008/0.030 through the true lens.
constexpr RotationExcess kOrbThroughRadtan{0.06, 0.1};

const Rgba8Image& jordanPond() {
  static const Rgba8Image world = media::readImage(dataDir() / "worlds/jordan_pond_4096x2048.jpg");
  return world;
}

struct Scene {
  RotationLog truth, prior;
  FrameStack frames;
};

/// The rotation `q_at(t)`, 100 Hz for `seconds`; frames through `lens` at rate_hz; the prior
/// is the truth turned by a smooth drift (up to ~1.5 deg) and 0.3 deg of jitter every 0.1 s
/// (what a UKF gets wrong, as in test_registration.cpp).
Scene scene(const TestLens& lens, const std::function<Quat(double)>& q_at, double seconds,
            double rate_hz, unsigned seed) {
  Scene s;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 0.3 * kDeg);
  for (int i = 0; i <= int(std::lround(seconds * 100)); ++i) {
    const double t = 0.01 * i;
    const Quat q = q_at(t);
    s.truth.t.push_back(t);
    s.truth.q_world_body.push_back(q);
    s.truth.valid.push_back(true);
    const Vec3 drift = kDeg * Vec3(std::sin(0.5 * t), std::cos(0.3 * t), 0.1 * t);
    const Vec3 jitter = i % 10 == 0 ? test::draw3(g, rng) : Vec3::Zero();
    s.prior.t.push_back(t);
    s.prior.q_world_body.push_back(expMap(drift + jitter) * q);
    s.prior.valid.push_back(true);
  }
  std::vector<Quat> q;
  std::vector<double> ts;
  for (int k = 0; k * (1.0 / rate_hz) <= seconds + 1e-9; ++k) {
    ts.push_back(k / rate_hz);
    q.push_back(*interpolateRotation(s.truth, ts.back(), 0.1));
  }
  s.frames = lensFrames(jordanPond(), lens, q, ts);
  return s;
}

/// A pan of pan_rad_s about the vertical with a nod of amplitude nod_rad (1 rad/s).
std::function<Quat(double)> panAndNod(double pan_rad_s, double nod_rad) {
  return [=](double t) {
    return Quat(Eigen::AngleAxisd(pan_rad_s * t, Vec3::UnitZ()) *
                Eigen::AngleAxisd(nod_rad * std::sin(t), Vec3::UnitY()));
  };
}

/// A camera model of the frames' size with the lens' principal point and a focal length.
render::CameraModel startModel(const TestLens& lens, double focal_px) {
  render::CameraModel m;
  m.width = lens.width;
  m.height = lens.height;
  m.fx = m.fy = float(focal_px);
  m.cx = float(lens.cx());
  m.cy = float(lens.cy());
  return m;
}

GaugeFreeErrors frameErrors(const align::Registration& r, const RotationLog& truth) {
  std::vector<Quat> est, tru;
  for (std::size_t k = 0; k < r.frame_times.size(); ++k) {
    tru.push_back(*interpolateRotation(truth, r.frame_times[k], 0.1));
    est.push_back(r.q_world_cam[k]);
  }
  return gaugeFreeErrors(est, tru);
}

/// Calibrates from start_focal_px, registers through the true lens, and compares.
void expectCalibrates(const char* name, const TestLens& lens, const Scene& s, double start_focal_px,
                      align::FeatureKind features, RotationExcess excess) {
  RegistrationOptions o;
  o.calibrate = lens.family;
  o.features = features;
  const auto r = refineRotations(s.frames, startModel(lens, start_focal_px), s.prior, 0.0, {}, o);
  ASSERT_TRUE(r.ok()) << r.reason();
  ASSERT_TRUE(r->report.lens);
  const align::LensEstimate& e = *r->report.lens;
  RegistrationOptions held = o;
  held.hold_lens = true;
  held.calibration_start_k1 = lens.k1;
  const auto truth_lens =
      refineRotations(s.frames, startModel(lens, lens.focal_px), s.prior, 0.0, {}, held);
  ASSERT_TRUE(truth_lens.ok()) << truth_lens.reason();
  const GaugeFreeErrors calibrated = frameErrors(*r, s.truth);
  const GaugeFreeErrors reference = frameErrors(*truth_lens, s.truth);
  const double focal_error = e.focal_px / lens.focal_px - 1;
  std::printf(
      "%s: start %.1f px, coarse %.1f px, f %.2f +- %.2f px (truth %.2f, error %+.3f %%), "
      "k1 %.5f +- %.5f (truth %.4f), %d rounds, turn %.1f deg\n"
      "  rotations calibrated %.4f/%.4f deg, true lens %.4f/%.4f deg; stages: calibrate %.2f "
      "s, match %.2f s, verify %.2f s, solve %.2f s (true lens: match %.2f s, solve %.2f s)\n"
      "  %s\n  true lens: %s (%d iterations, converged %d), calibrated: %d iterations, converged "
      "%d\n",
      name, start_focal_px, e.coarse_focal_px, e.focal_px, e.focal_sigma_px, lens.focal_px,
      100 * focal_error, e.k1, e.k1_sigma, lens.k1, e.rounds, e.turn_deg, calibrated.mean_deg,
      calibrated.max_deg, reference.mean_deg, reference.max_deg, r->report.stages.calibrate_s,
      r->report.stages.match_s, r->report.stages.verify_s, r->report.stages.solve_s,
      truth_lens->report.stages.match_s, truth_lens->report.stages.solve_s,
      r->report.summary().c_str(), truth_lens->report.summary().c_str(),
      truth_lens->report.solver_iterations, int(truth_lens->report.solver_converged),
      r->report.solver_iterations, int(r->report.solver_converged));
  EXPECT_EQ(e.family, lens.family);
  EXPECT_LT(std::abs(focal_error), kMaxFocalError);
  EXPECT_NEAR(e.k1, lens.k1, kMaxK1Error);
  EXPECT_GT(e.focal_sigma_px, 0.0);
  EXPECT_EQ(r->report.frames_linked, s.frames.count()) << r->report.summary();
  EXPECT_LT(calibrated.mean_deg, reference.mean_deg + excess.mean_deg);
  EXPECT_LT(calibrated.max_deg, reference.max_deg + excess.max_deg);
}

/// OpenCV-style fisheye, 640 x 480, 150 deg across the diagonal, k1 -0.02.
TestLens fisheye() {
  TestLens l;
  l.family = LensFamily::kFisheye;
  l.k1 = -0.02;
  const double theta = 75 * kDeg;
  l.focal_px = std::hypot(l.width / 2.0, l.height / 2.0) / (theta * (1 + l.k1 * theta * theta));
  return l;
}

/// Pinhole with radial distortion, 640 x 480, about 77 deg across, k1 -0.08.
TestLens radtan() {
  TestLens l;
  l.family = LensFamily::kRadtan;
  l.focal_px = 400;
  l.k1 = -0.08;
  return l;
}

#define UKFPANO_REQUIRE_WORLD() UKFPANO_REQUIRE_DATA(dataDir() / "worlds/jordan_pond_4096x2048.jpg")

TEST(SelfCalibration, FisheyeFocalWithinOnePercentFromAStartThirtyPercentOff) {
  UKFPANO_REQUIRE_WORLD();
  const TestLens lens = fisheye();
  const Scene s = scene(lens, panAndNod(0.22, 0.15), 12.0, 3.0, 22);
  expectCalibrates("fisheye, start +30 %", lens, s, 1.3 * lens.focal_px, align::FeatureKind::kOrb,
                   kAsGoodAsTheTrueLens);
}

TEST(SelfCalibration, RadtanFromAFocalThirtyPercentShort) {
  UKFPANO_REQUIRE_WORLD();
  const TestLens lens = radtan();
  const Scene s = scene(lens, panAndNod(0.22, 0.15), 12.0, 3.0, 23);
  // (SIFT gets the rotations as good as through the true lens: docs/registration.md; left out
  // here for CI time.)
  expectCalibrates("radtan, start -30 %, ORB", lens, s, 0.7 * lens.focal_px,
                   align::FeatureKind::kOrb, kOrbThroughRadtan);
}

/// A pan of 0.4 deg/s for 5 s (2 deg): the pixel motion is f times an angle the prior knows to
/// a few tenths of a degree, and the frames' geometry barely differs from a shift.
TEST(SelfCalibration, RefusesWhenTheCameraBarelyTurns) {
  UKFPANO_REQUIRE_WORLD();
  const TestLens lens = fisheye();
  const Scene s = scene(lens, panAndNod(0.4 * kDeg, 0.0), 5.0, 3.0, 24);
  RegistrationOptions o;
  o.calibrate = lens.family;
  const auto r = refineRotations(s.frames, startModel(lens, lens.focal_px), s.prior, 0.0, {}, o);
  ASSERT_FALSE(r.ok());
  std::printf("barely turning: %s\n", r.reason().c_str());
  EXPECT_NE(r.reason().find("constrain"), std::string::npos) << r.reason();
}

/// A pan of 5 deg: the fisheye still fixes the focal length (measured 317.8 +- 0.6 px against
/// 316.4), but not to the 0.1 % asked for here.
TEST(SelfCalibration, RefusesAFocalLessCertainThanAsked) {
  UKFPANO_REQUIRE_WORLD();
  const TestLens lens = fisheye();
  const Scene s = scene(lens, panAndNod(1.0 * kDeg, 0.0), 5.0, 3.0, 25);
  RegistrationOptions o;
  o.calibrate = lens.family;
  o.calibration_max_focal_sigma = 0.001;
  const auto r = refineRotations(s.frames, startModel(lens, lens.focal_px), s.prior, 0.0, {}, o);
  ASSERT_FALSE(r.ok());
  std::printf("small pan: %s\n", r.reason().c_str());
  EXPECT_NE(r.reason().find("does not constrain the focal length: f "), std::string::npos)
      << r.reason();
}

/// The prior turns twice as far as the frames (a gyro scale error, or a wrong axis mapping):
/// the images still fix the fisheye's focal length, the prior's turns alone give half of it,
/// and the calibration refuses rather than trust a prior that holds the focal length's scale.
TEST(SelfCalibration, RefusesAPriorWhoseTurnsAreWrongInSize) {
  UKFPANO_REQUIRE_WORLD();
  const TestLens lens = fisheye();
  Scene s = scene(lens, panAndNod(0.22, 0.0), 6.0, 3.0, 29);
  for (std::size_t i = 0; i < s.prior.size(); ++i)
    s.prior.q_world_body[i] = Quat(Eigen::AngleAxisd(2.0 * 0.22 * s.prior.t[i], Vec3::UnitZ()));
  RegistrationOptions o;
  o.calibrate = lens.family;
  const auto r = refineRotations(s.frames, startModel(lens, lens.focal_px), s.prior, 0.0, {}, o);
  ASSERT_FALSE(r.ok());
  std::printf("scaled prior: %s\n", r.reason().c_str());
  EXPECT_NE(r.reason().find("the prior's rotations are wrong in size"), std::string::npos)
      << r.reason();
}

/// Frames that zoom 3 % per frame while panning (the image of a scene the camera flies
/// towards): most pairs fit no rotation, and the calibration says so.
TEST(SelfCalibration, RefusesFramesThatTranslate) {
  UKFPANO_REQUIRE_WORLD();
  TestLens lens = fisheye();
  const Scene s = scene(lens, panAndNod(0.1, 0.0), 3.0, 2.0, 30);
  FrameStack zooming = s.frames;
  for (std::size_t k = 0; k < s.frames.count(); ++k) {
    TestLens zoomed = lens;
    zoomed.focal_px *= std::pow(1.03, double(k));
    const Quat q = *interpolateRotation(s.truth, s.frames.ts[k], 0.1);
    const FrameStack one = lensFrames(jordanPond(), zoomed, {q}, {s.frames.ts[k]});
    std::copy(one.rgba.begin(), one.rgba.end(), zooming.frame(k));
  }
  RegistrationOptions o;
  o.calibrate = lens.family;
  const auto r = refineRotations(zooming, startModel(lens, lens.focal_px), s.prior, 0.0, {}, o);
  ASSERT_FALSE(r.ok());
  std::printf("zooming: %s\n", r.reason().c_str());
  EXPECT_NE(r.reason().find("fit no rotation"), std::string::npos) << r.reason();
}

/// A roll of 40 deg about the optical axis: a large rotation, but the image turns about the
/// principal point whatever the focal length.
TEST(SelfCalibration, RefusesARollAboutTheOpticalAxis) {
  UKFPANO_REQUIRE_WORLD();
  const TestLens lens = fisheye();
  const auto roll = [](double t) {
    return Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(0.14 * t, Vec3::UnitX()));
  };
  const Scene s = scene(lens, roll, 5.0, 3.0, 26);
  RegistrationOptions o;
  o.calibrate = lens.family;
  const auto r = refineRotations(s.frames, startModel(lens, lens.focal_px), s.prior, 0.0, {}, o);
  ASSERT_FALSE(r.ok());
  std::printf("rolling: %s\n", r.reason().c_str());
  EXPECT_NE(r.reason().find("constrain"), std::string::npos) << r.reason();
}

class SelfCalibrationCli : public TempDirTest {
 protected:
  std::string path(const char* name) const { return (dir_ / name).string(); }
};

TEST_F(SelfCalibrationCli, RefineWritesALensFileThatOpenCvReadsAndRefusesWithoutOne) {
  UKFPANO_REQUIRE_WORLD();
  const TestLens lens = fisheye();
  const Scene s = scene(lens, panAndNod(0.22, 0.15), 12.0, 2.0, 27);
  io::writeCameraFile(path("cam.mat"), s.frames);
  io::writeRotationCsv(path("prior.csv"), s.prior);
  const std::string common = " --rotations " + path("prior.csv") +
                             " --time-offset 0 --calibrate-lens fisheye --lens-out " +
                             path("lens.yml") + " --out " + path("out.csv");
  const CliRun r = runCli("refine --cam " + path("cam.mat") + common);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::printf("%s", r.output.c_str());
  EXPECT_NE(r.output.find("refine: lens fisheye 640 x 480: f "), std::string::npos) << r.output;
  cv::FileStorage fs(path("lens.yml"), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat K, D;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> D;
  EXPECT_EQ(int(fs["image_width"]), lens.width);
  EXPECT_EQ(int(fs["image_height"]), lens.height);
  EXPECT_EQ(int(fs["fisheye_model"]), 1);
  ASSERT_EQ(K.rows, 3);
  ASSERT_EQ(K.cols, 3);
  EXPECT_LT(std::abs(K.at<double>(0, 0) / lens.focal_px - 1), kMaxFocalError);
  EXPECT_EQ(K.at<double>(1, 1), K.at<double>(0, 0));
  EXPECT_EQ(K.at<double>(0, 2), lens.cx());
  EXPECT_EQ(K.at<double>(1, 2), lens.cy());
  ASSERT_EQ(D.total(), 4u);
  EXPECT_NEAR(D.at<double>(0), lens.k1, kMaxK1Error);
  for (int k = 1; k < 4; ++k) EXPECT_EQ(D.at<double>(k), 0.0);
  // The file is a lens the other commands take.
  const render::CameraModel reread = media::readLensFile(path("lens.yml"));
  EXPECT_EQ(reread.kind, render::CameraKind::kFisheye);

  // Frames that barely turn: the reason, exit 3, neither output written.
  const Scene still = scene(lens, panAndNod(0.4 * kDeg, 0.0), 2.0, 2.0, 28);
  fs::remove(path("lens.yml"));
  fs::remove(path("out.csv"));
  io::writeCameraFile(path("still.mat"), still.frames);
  io::writeRotationCsv(path("prior.csv"), still.prior);
  const CliRun refused = runCli("refine --cam " + path("still.mat") + common);
  EXPECT_EQ(refused.exit_code, 3) << refused.output;
  EXPECT_NE(refused.output.find("cannot self-calibrate the lens"), std::string::npos)
      << refused.output;
  EXPECT_FALSE(fs::exists(path("lens.yml")));
  EXPECT_FALSE(fs::exists(path("out.csv")));
}

}  // namespace
}  // namespace ukfpano::test
