// The IMU-to-camera rotation: parsing and applying --imu-to-cam, and its estimate from the gyro
// against the image motion with the clock offset: exact pair rotations from a known motion
// (several mappings, a rotation that is no permutation, the identity, one-axis motion, too
// little motion), and frames synthesised from the Jordan Pond world.
#include <cmath>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "render_support.hpp"
#include "ukfpano/align/imu_to_camera.hpp"
#include "ukfpano/filter/imu_to_camera.hpp"
#include "ukfpano/filter/interpolation.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/render/frame_rotations.hpp"

namespace ukfpano::test {
namespace {

using align::estimateImuToCamera;
using align::ImageRotation;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// Bounds measured 2026-12-15 with about twice the margin of the worst case (on the right).
/// Recovered rotation against the truth, exact pair rotations, 0.01 deg/s gyro noise.
constexpr double kExactRotationDeg = 0.03;  // 0.016 deg (identity)
/// With the pair rotations measured on synthesised 320 x 240 frames (feature noise).
constexpr double kImageRotationDeg = 0.12;  // 0.057 deg (tilted)
/// Offset error: exact pairs / synthesised frames (the gyro at 200 Hz, 1 ms fine steps).
constexpr double kExactOffsetS = 0.25e-3;  // 0.121 ms
constexpr double kImageOffsetS = 0.45e-3;  // 0.22 ms
/// Gyro bias error (rad/s) with exact pairs.
constexpr double kBiasRadS = 2e-4;  // 1.02e-4 rad/s
/// A clear mapping: its cost at most this fraction of the runner-up's.
constexpr double kMinConfidence = 0.9;

/// Angular velocity of the camera (camera frame, rad/s): three axes, incommensurate
/// frequencies, up to ~0.9 rad/s; `axes` scales each (0 switches an axis off).
Vec3 cameraRate(double t, const Vec3& axes) {
  return axes.cwiseProduct(Vec3(0.5 * std::sin(1.3 * t) + 0.25 * std::sin(3.1 * t + 1.0),
                                0.4 * std::sin(0.9 * t + 2.0) + 0.25 * std::sin(2.3 * t),
                                0.6 * std::sin(0.7 * t + 0.5) + 0.25 * std::sin(1.9 * t + 2.0)));
}

struct Scene {
  RotationLog truth;  ///< q_world_cam at 1 kHz, t in [0, duration]
  ImuLog gyro;        ///< IMU axes, bias and noise, 200 Hz
  std::vector<double> frame_ts;
  std::vector<ImageRotation> pairs;  ///< exact, frame k to k + 1
};

struct SceneSpec {
  Mat3 R_cam_imu = Mat3::Identity();
  double offset_s = 0.0;
  Vec3 axes = Vec3::Ones();
  Vec3 bias_rad_s = Vec3(0.014, -0.010, 0.006);  ///< ~0.8 deg/s, as on the GoPro
  double duration_s = 12.0;
  double frame_rate_hz = 10.0;
};

Scene makeScene(const SceneSpec& s) {
  Scene out;
  Quat q = Quat::Identity();
  constexpr double kStep = 1e-3;
  for (int k = 0; k * kStep <= s.duration_s + 1e-9; ++k) {
    const double t = k * kStep;
    out.truth.t.push_back(t);
    out.truth.q_world_body.push_back(q);
    out.truth.valid.push_back(true);
    q = (q * expMap(cameraRate(t + 0.5 * kStep, s.axes) * kStep)).normalized();
  }
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.01 * kDeg * std::sqrt(200.0));
  for (int k = 0; k * 0.005 <= s.duration_s; ++k) {
    const double t = k * 0.005;
    out.gyro.push_back({.t = t,
                        .gyro_rad_s = s.R_cam_imu.transpose() * cameraRate(t, s.axes) +
                                      s.bias_rad_s + test::draw3(noise, rng)});
  }
  // Frames captured from 1.5 s to duration - 1.5 s (the offset search needs gyro around them).
  for (double t = 1.5; t <= s.duration_s - 1.5; t += 1.0 / s.frame_rate_hz)
    out.frame_ts.push_back(t + s.offset_s);
  for (std::size_t k = 0; k + 1 < out.frame_ts.size(); ++k) {
    const Quat qi = *interpolateRotation(out.truth, out.frame_ts[k] - s.offset_s, 0.1);
    const Quat qj = *interpolateRotation(out.truth, out.frame_ts[k + 1] - s.offset_s, 0.1);
    out.pairs.push_back(
        {.i = k, .j = k + 1, .R_j_i = (qj.conjugate() * qi).toRotationMatrix(), .inliers = 100});
  }
  return out;
}

double angleDeg(const Mat3& a, const Mat3& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() / kDeg;
}

Mat3 mapping(const std::string& text) { return parseImuToCamera(text).value(); }

TEST(ImuToCameraParse, AxisMappingsAndQuaternions) {
  const Mat3 R = mapping("z,-x,-y");
  // camera x = IMU z, camera y = -IMU x, camera z = -IMU y.
  EXPECT_TRUE(IsNear(Vec3(R * Vec3(0, 0, 1)), Vec3(1, 0, 0), tol::kRoundOff));
  EXPECT_TRUE(IsNear(Vec3(R * Vec3(1, 0, 0)), Vec3(0, -1, 0), tol::kRoundOff));
  EXPECT_TRUE(IsNear(Vec3(R * Vec3(0, 1, 0)), Vec3(0, 0, -1), tol::kRoundOff));
  EXPECT_TRUE(mapping("x,y,z").isIdentity());
  EXPECT_TRUE(mapping(" +x, y ,z").isIdentity());
  EXPECT_EQ(axisMappingName(R), "z,-x,-y");
  const Quat q(Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()));
  const Mat3 Rq = mapping(std::to_string(q.w()) + "," + std::to_string(q.x()) + "," +
                          std::to_string(q.y()) + "," + std::to_string(q.z()));
  EXPECT_LT(angleDeg(Rq, q.toRotationMatrix()), 1e-4);
  EXPECT_FALSE(axisMappingName(Rq));
}

TEST(ImuToCameraParse, RefusesWhatIsNoRotation) {
  const std::pair<const char*, const char*> bad[] = {
      {"x,y", "three"},        {"x,x,z", "twice"},    {"x,y,-z", "mirror"},
      {"x,y,w", "signed IMU"}, {"1,0,0,0.5", "norm"}, {"1,0,0", "four"},
      {"1,a,0,0", "number"},   {"", "empty"},         {"x,y,z,", "three"},
  };
  for (const auto& [text, why] : bad) {
    const auto r = parseImuToCamera(text);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.reason().find(why), std::string::npos) << text << ": " << r.reason();
  }
}

TEST(ImuToCameraParse, TwentyFourDistinctProperPermutations) {
  const auto& all = signedAxisPermutations();
  EXPECT_TRUE(all[0].isIdentity());
  for (std::size_t a = 0; a < all.size(); ++a) {
    EXPECT_NEAR(all[a].determinant(), 1.0, tol::kRoundOff);
    EXPECT_EQ(mapping(*axisMappingName(all[a])), all[a]);
    for (std::size_t b = 0; b < a; ++b) EXPECT_FALSE(all[a].isApprox(all[b]));
  }
}

TEST(ImuToCameraApply, RotatesSamplesAndFaultMask) {
  PreparedImu imu;
  imu.samples.push_back({.t = 0, .gyro_rad_s = Vec3(1, 2, 3), .accel_g = Vec3(4, 5, 6)});
  imu.fault_mask.push_back(std::uint8_t(1u << kWx | 1u << kAy));
  const Mat3 R = mapping("z,-x,-y");
  rotateImu(imu, R);
  EXPECT_TRUE(IsNear(imu.samples[0].gyro_rad_s, Vec3(3, -1, -2), tol::kRoundOff));
  EXPECT_TRUE(IsNear(imu.samples[0].accel_g, Vec3(6, -4, -5), tol::kRoundOff));
  // IMU wx is camera wy; IMU ay is camera az.
  EXPECT_EQ(imu.fault_mask[0], std::uint8_t(1u << kWy | 1u << kAz));
}

struct Truth {
  const char* name;
  Mat3 R_cam_imu;
  double offset_s;
};

TEST(ImuToCameraEstimate, RecoversMappingsRotationsAndOffsetFromExactPairs) {
  const Mat3 tilted =
      Eigen::AngleAxisd(0.6, Vec3(0.3, -1.0, 0.5).normalized()).toRotationMatrix();  // 34 deg
  const Truth cases[] = {{"identity", Mat3::Identity(), 0.0},
                         {"z,-x,-y", mapping("z,-x,-y"), 0.137},
                         {"-y,-z,x", mapping("-y,-z,x"), -0.42},
                         {"tilted", tilted, 0.25},
                         {"tilted * y,z,x", tilted * mapping("y,z,x"), -0.08}};
  for (const Truth& c : cases) {
    const Scene s = makeScene({.R_cam_imu = c.R_cam_imu, .offset_s = c.offset_s});
    const auto r = estimateImuToCamera(s.pairs, s.frame_ts, s.gyro);
    ASSERT_TRUE(r.ok()) << c.name << ": " << r.reason();
    EXPECT_LT(angleDeg(r->R_cam_imu, c.R_cam_imu), kExactRotationDeg) << c.name;
    EXPECT_NEAR(r->offset_s, c.offset_s, kExactOffsetS) << c.name;
    EXPECT_TRUE(IsNear(Vec3(r->gyro_bias_rad_s), Vec3(0.014, -0.010, 0.006), kBiasRadS)) << c.name;
    EXPECT_TRUE(r->constrained[0] && r->constrained[1] && r->constrained[2]) << c.name;
    std::printf(
        "%s: rotation error %.4f deg, offset error %.3f ms, bias error %.2e rad/s, "
        "confidence %.3f\n",
        c.name, angleDeg(r->R_cam_imu, c.R_cam_imu), 1e3 * (r->offset_s - c.offset_s),
        (r->gyro_bias_rad_s - Vec3(0.014, -0.010, 0.006)).norm(), r->confidence);
    const bool permutation = axisMappingName(c.R_cam_imu).has_value();
    EXPECT_EQ(r->mapping_fits, permutation) << c.name;
    if (permutation) {
      EXPECT_TRUE(r->mapping.isApprox(c.R_cam_imu)) << c.name;
      EXPECT_TRUE(r->chosen.isApprox(c.R_cam_imu)) << c.name;
      EXPECT_GT(r->confidence, kMinConfidence) << c.name;
      EXPECT_TRUE(r->tied.empty()) << c.name;
    } else {
      EXPECT_LT(angleDeg(r->chosen, c.R_cam_imu), kExactRotationDeg) << c.name;
    }
  }
}

TEST(ImuToCameraEstimate, MotionAboutOneAxisConstrainsOnlyThatAxis) {
  // A pan about camera z with a varying rate: camera z's IMU axis is known, the turn about it
  // is not (every mapping that sends IMU x to camera z fits).
  const Mat3 truth = mapping("y,z,x");
  const Scene s = makeScene({.R_cam_imu = truth, .offset_s = 0.1, .axes = Vec3(0, 0, 1)});
  const auto r = estimateImuToCamera(s.pairs, s.frame_ts, s.gyro);
  ASSERT_TRUE(r.ok()) << r.reason();
  EXPECT_FALSE(r->constrained[0]);
  EXPECT_FALSE(r->constrained[1]);
  EXPECT_TRUE(r->constrained[2]);
  EXPECT_TRUE(IsNear(Vec3(r->R_cam_imu.row(2).transpose()), Vec3(truth.row(2).transpose()),
                     kExactRotationDeg * kDeg));
  EXPECT_TRUE(r->mapping.row(2).isApprox(truth.row(2)));
  EXPECT_EQ(r->tied.size(), 3u);
  EXPECT_NEAR(r->offset_s, 0.1, kExactOffsetS);
  EXPECT_GT(r->confidence, kMinConfidence);  // against mappings that move camera z
  std::printf("one axis: camera axis uncertainty %.3g %.3g %.3g deg, confidence %.3f\n",
              r->axis_uncertainty_deg(0), r->axis_uncertainty_deg(1), r->axis_uncertainty_deg(2),
              r->confidence);
}

TEST(ImuToCameraEstimate, RefusesTooLittleMotion) {
  const Scene s = makeScene({.axes = Vec3::Constant(0.002)});
  const auto r = estimateImuToCamera(s.pairs, s.frame_ts, s.gyro);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.reason().find("too little motion"), std::string::npos) << r.reason();
}

TEST(ImuToCameraEstimate, RefusesAConstantRateThatLooksLikeBias) {
  Scene s = makeScene({.axes = Vec3::Zero()});
  // A constant turn about camera z: the same as a gyro bias for any rotation.
  const Mat3 R_step = Eigen::AngleAxisd(-0.03, Vec3::UnitZ()).toRotationMatrix();
  for (ImageRotation& p : s.pairs) p.R_j_i = R_step;
  for (ImuSample& g : s.gyro) g.gyro_rad_s += Vec3(0, 0, 0.3);
  const auto r = estimateImuToCamera(s.pairs, s.frame_ts, s.gyro);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.reason().find("does not constrain"), std::string::npos) << r.reason();
}

TEST(ImuToCameraEstimate, RefusesTooFewPairs) {
  Scene s = makeScene({});
  s.pairs.resize(5);
  const auto r = estimateImuToCamera(s.pairs, s.frame_ts, s.gyro);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.reason().find("frame pairs"), std::string::npos) << r.reason();
}

TEST(ImuToCameraFrames, RecoversTheRotationFromSynthesisedFrames) {
  const auto world_file = dataDir() / "worlds/jordan_pond_4096x2048.jpg";
  UKFPANO_REQUIRE_DATA(world_file);
  const Rgba8Image world = media::readImage(world_file);
  const Truth cases[] = {
      {"z,-x,-y", mapping("z,-x,-y"), 0.21},
      {"tilted", Eigen::AngleAxisd(0.5, Vec3(1.0, 0.4, -0.7).normalized()).toRotationMatrix(),
       -0.33}};
  for (const Truth& c : cases) {
    // 90 frames at 10 Hz (a 9 s scene's 60 give 2 ms of offset error: less motion to time).
    const Scene s = makeScene({.R_cam_imu = c.R_cam_imu, .offset_s = c.offset_s});
    sim::SynthJob job;
    job.camera = render::defaultPinhole();
    job.world = &world;
    job.supersample = 1;
    for (double ts : s.frame_ts) {
      job.R_world_cam.push_back(
          render::toMat3(*interpolateRotation(s.truth, ts - c.offset_s, 0.1)));
      job.ts.push_back(ts);
    }
    const FrameStack frames = sim::synthesizeCpu(job);
    const auto r = estimateImuToCamera(frames, job.camera, s.gyro);
    ASSERT_TRUE(r.ok()) << c.name << ": " << r.reason();
    EXPECT_LT(angleDeg(r->R_cam_imu, c.R_cam_imu), kImageRotationDeg) << c.name;
    EXPECT_NEAR(r->offset_s, c.offset_s, kImageOffsetS) << c.name;
    EXPECT_TRUE(r->constrained[0] && r->constrained[1] && r->constrained[2]) << c.name;
    std::printf(
        "%s: rotation error %.3f deg, offset error %.2f ms, confidence %.3f, "
        "residual %.3f deg, %zu pairs\n",
        c.name, angleDeg(r->R_cam_imu, c.R_cam_imu), 1e3 * (r->offset_s - c.offset_s),
        r->confidence, r->residual_rms_deg, r->pairs);
  }
}

}  // namespace
}  // namespace ukfpano::test

namespace ukfpano::test {
namespace {

/// t, g0, g1, g2 rows of the GoPro reference telemetry (a '#' header line).
ImuLog readGyroCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  ImuLog log;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    ImuSample s;
    std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &s.t, &s.gyro_rad_s.x(), &s.gyro_rad_s.y(),
                &s.gyro_rad_s.z());
    log.push_back(s);
  }
  return log;
}

std::vector<double> readTimes(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<double> t;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') t.push_back(std::stod(line));
  return t;
}

/// Every frame of the video, the central crop_w x crop_h, RGBA.
FrameStack centralFrames(const std::filesystem::path& video, int crop_w, int crop_h,
                         const std::vector<double>& ts) {
  cv::VideoCapture cap(video.string());
  FrameStack f;
  f.width = crop_w;
  f.height = crop_h;
  cv::Mat bgr, rgba;
  // Debian's OpenCV/FFmpeg returns false once at frame 28 of karma.mp4 and then goes on with
  // the same frame: a few failed reads in a row end the video, one does not.
  int failures = 0;
  while (f.ts.size() < ts.size() && failures < 3) {
    if (!cap.read(bgr)) {
      ++failures;
      continue;
    }
    failures = 0;
    const cv::Rect roi((bgr.cols - crop_w) / 2, (bgr.rows - crop_h) / 2, crop_w, crop_h);
    cv::cvtColor(bgr(roi), rgba, cv::COLOR_BGR2RGBA);
    f.rgba.insert(f.rgba.end(), rgba.data, rgba.data + f.frameBytes());
    f.ts.push_back(ts[f.ts.size()]);
  }
  return f;
}

/// Karma (reference gyro, the central 480 x 320 of the frames, pinhole 580 px, measured
/// 2026-12-15): camera z = IMU axis 0 with confidence 0.95 against mappings that move camera
/// z, camera z's direction known to 0.80 deg, x and y to 8.7 deg (the pan turns about z only),
/// offset +20.8 ms. Bounds with margin:
constexpr double kKarmaMinConfidence = 0.8;
constexpr double kKarmaMaxAxisDeg = 1.2;  ///< camera z's uncertainty
constexpr double kKarmaOffsetS = 0.021, kKarmaOffsetToleranceS = 0.01;

TEST(ImuToCameraKarma, FindsWhichGyroAxisIsTheCamerasUp) {
  const auto dir = dataDir() / "real/gopro_karma";
  UKFPANO_REQUIRE_DATA(dir / "karma.mp4");
  const ImuLog gyro = readGyroCsv(dir / "reference/gyro.csv");
  const std::vector<double> ts = readTimes(dir / "reference/frames.csv");
  const FrameStack frames = centralFrames(dir / "karma.mp4", 480, 320, ts);
  ASSERT_EQ(frames.count(), ts.size());
  render::CameraModel cam;
  cam.width = frames.width;
  cam.height = frames.height;
  cam.fx = cam.fy = 580.0f;
  cam.cx = 0.5f * float(frames.width - 1);
  cam.cy = 0.5f * float(frames.height - 1);
  const auto r = estimateImuToCamera(frames, cam, gyro);
  ASSERT_TRUE(r.ok()) << r.reason();
  std::printf(
      "karma: mapping %s (camera z within %.2f deg of it), confidence %.3f, runner-up %s, "
      "%zu tied, axis uncertainty %.2f %.2f %.2f deg, offset %+.4f s (confidence %.3f), "
      "bias %.3f %.3f %.3f deg/s, residual %.3f deg, %zu pairs, largest %.2f deg\n",
      axisMappingName(r->mapping)->c_str(), r->mapping_angle_deg, r->confidence,
      axisMappingName(r->runner_up)->c_str(), r->tied.size(), r->axis_uncertainty_deg(0),
      r->axis_uncertainty_deg(1), r->axis_uncertainty_deg(2), r->offset_s, r->offset_confidence,
      r->gyro_bias_rad_s(0) / kDeg, r->gyro_bias_rad_s(1) / kDeg, r->gyro_bias_rad_s(2) / kDeg,
      r->residual_rms_deg, r->pairs, r->max_rotation_deg);
  // The pan turns about camera z only: z is found, the turn about it is not.
  EXPECT_FALSE(r->constrained[0]);
  EXPECT_FALSE(r->constrained[1]);
  ASSERT_TRUE(r->constrained[2]);
  EXPECT_LT(r->axis_uncertainty_deg(2), kKarmaMaxAxisDeg);
  EXPECT_TRUE(r->mapping.row(2).isApprox(Eigen::RowVector3d(1, 0, 0)))
      << "camera z = " << r->mapping.row(2);
  EXPECT_EQ(r->tied.size(), 3u);
  EXPECT_TRUE(r->mapping_fits);
  EXPECT_GT(r->confidence, kKarmaMinConfidence);
  EXPECT_NEAR(r->offset_s, kKarmaOffsetS, kKarmaOffsetToleranceS);
}

}  // namespace
}  // namespace ukfpano::test
