// `ukfpano synth` and `ukfpano render` from the command line: a small end-to-end run, and bad
// input giving one clear error, the documented exit code and no partial output.
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "cli_support.hpp"
#include "lens_support.hpp"
#include "mat_writer.hpp"
#include "render_support.hpp"
#include "ukfpano/filter/imu_to_camera.hpp"
#include "ukfpano/filter/interpolation.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/gains_file.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/media/lens_file.hpp"
#include "ukfpano/render/frame_rotations.hpp"
#include "ukfpano/render/photometric.hpp"
#include "ukfpano/sim/procedural_world.hpp"
#include "ukfpano/sim/synth.hpp"
#include "xmp_check.hpp"

namespace ukfpano {
namespace {

class CliRender : public Cli {
 protected:
  void SetUp() override {
    Cli::SetUp();
    media::writeImage(path("world.png"), sim::proceduralWorld(512));
    // Two seconds of a slow turn about z (0.5 rad/s), at 100 Hz from t = 100 s.
    RotationLog log;
    for (int i = 0; i <= 200; ++i) {
      log.t.push_back(100.0 + 0.01 * i);
      log.q_world_body.push_back(Quat(Eigen::AngleAxisd(0.005 * i, Vec3::UnitZ())));
      log.valid.push_back(true);
    }
    io::writeRotationCsv(path("rot.csv"), log);
  }
  CliRun synth(const std::string& extra = "") {
    return runCli("synth --world " + path("world.png") + " --rotations " + path("rot.csv") +
                  " --rate 5 --supersample 1 --out " + path("cam.mat") + " " + extra);
  }
  CliRun render(const std::string& cam, const std::string& out, const std::string& extra = "") {
    return runCli("render --cam " + cam + " --rotations " + path("rot.csv") + " --out " + out +
                  " --width 256 " + extra);
  }
};

TEST_F(CliRender, SynthThenRenderWritesAPanoramaWithAlpha) {
  const CliRun s = synth("--offset 0.05");
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const FrameStack frames = io::loadCameraFile(path("cam.mat"));
  EXPECT_EQ(frames.ts.size(), 11u);
  EXPECT_DOUBLE_EQ(frames.ts.front(), 100.05);
  const CliRun r = render(path("cam.mat"), path("pano.png"), "--time-offset 0.05");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("renderer:"), std::string::npos) << r.output;  // says which device
  const Rgba8Image pano = media::readImage(path("pano.png"));
  EXPECT_EQ(pano.width, 256);
  EXPECT_EQ(pano.height, 128);
  // A slow turn about z at the horizon: covered pixels opaque, the sky and ground transparent.
  EXPECT_EQ(pano.at(128, 64)[3], 255);
  EXPECT_EQ(pano.at(128, 2)[3], 0);
  EXPECT_EQ(pano.at(128, 125)[3], 0);
  // The last frame (ts 102.05) minus the offset is inside the log; without the offset it is not.
  const CliRun late = render(path("cam.mat"), path("pano2.png"));
  ASSERT_EQ(late.exit_code, 0) << late.output;
  EXPECT_NE(late.output.find("skipped 1 outside the rotation time range"), std::string::npos)
      << late.output;
  expectNoTemporaries();
}

TEST_F(CliRender, SynthAppliesGainsAndVignetting) {
  ASSERT_EQ(synth("--cpu").exit_code, 0);
  const FrameStack clean = io::loadCameraFile(path("cam.mat"));
  std::vector<glm::vec3> gains(clean.count(), glm::vec3(1.0f));
  gains[3] = glm::vec3(0.5f, 0.75f, 1.0f);  // per channel: the file gets 3 columns
  media::writeGainsFile(path("gains.txt"), gains);
  const CliRun s = synth("--cpu --gains " + path("gains.txt") + " --vignetting -0.3,0,0");
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const FrameStack dim = io::loadCameraFile(path("cam.mat"));
  ASSERT_EQ(dim.count(), clean.count());
  const render::CameraModel cam = render::defaultPinhole();
  const float scale = render::vignettingScale(cam);
  // Every byte is the clean one times gain and fall-off, rounded: checked at the centre, a
  // corner and an edge of every frame.
  for (std::size_t k = 0; k < dim.count(); ++k)
    for (const auto& [x, y] : {std::pair{160, 120}, std::pair{0, 0}, std::pair{319, 100}}) {
      const float V = render::vignettingFactor(cam, {-0.3f, 0, 0}, scale, glm::vec2(x, y));
      for (int c = 0; c < 3; ++c) {
        const std::size_t i = (std::size_t(y) * 320 + std::size_t(x)) * 4 + std::size_t(c);
        const float want = std::min(255.0f, float(clean.frame(k)[i]) * gains[k][c] * V);
        EXPECT_NEAR(dim.frame(k)[i], want, 0.5f) << "frame " << k << " (" << x << ", " << y << ")";
      }
    }
}

TEST_F(CliRender, SynthRefusesBadGainsAndVignettingWithOneLineAndNoOutput) {
  ASSERT_EQ(synth("--cpu").exit_code, 0);
  const std::size_t frames = io::loadCameraFile(path("cam.mat")).count();
  fs::remove(path("cam.mat"));
  media::writeGainsFile(path("short.txt"), std::vector<glm::vec3>(frames - 1, glm::vec3(1.0f)));
  {
    std::ofstream(path("zero.txt")) << std::string(frames - 1, '\n') << "1\n0\n";
    std::ofstream(path("mixed.txt")) << "1\n1 1 1\n";
  }
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"--gains " + path("short.txt"),
       "holds " + std::to_string(frames - 1) + " gains for " + std::to_string(frames) + " frames"},
      {"--gains " + path("zero.txt"), "is not a finite positive number"},
      {"--gains " + path("mixed.txt"), "line 2 holds 3 numbers, the first 1"},
      {"--gains " + path("missing.txt"), "cannot be read"},
      // 1 - 1.2 r^2 is zero at r = 0.91, inside the frame (its corners are at r = 0.9975).
      {"--vignetting -1.2,0,0", "inside the frame"},
      {"--vignetting 0.5,-3,0", "inside the frame"},
  };
  for (const Case& c : cases) {
    const CliRun r = synth("--cpu " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find("ukfpano: error: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
    // The frame count line, then the one error line.
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 2) << r.output;
    EXPECT_FALSE(fs::exists(path("cam.mat"))) << c.args;
  }
  const CliRun usage = synth("--cpu --vignetting 0.1,0.2");
  EXPECT_EQ(usage.exit_code, 1) << usage.output;
  EXPECT_FALSE(fs::exists(path("cam.mat")));
  expectNoTemporaries();
}

// --exposure auto (the default) estimates and compensates, streamed or gathered alike; off
// renders the frames as they are.
TEST_F(CliRender, ExposureAutoCompensatesAndOffRendersTheFramesAsTheyAre) {
  ASSERT_EQ(synth("--cpu --log-normal-gains 0.2 --vignetting -0.3,0,0").exit_code, 0);
  const CliRun on = render(path("cam.mat"), path("on.png"), "--cpu");
  ASSERT_EQ(on.exit_code, 0) << on.output;
  EXPECT_NE(on.output.find("exposure: gains"), std::string::npos) << on.output;
  const CliRun gathered = render(path("cam.mat"), path("gathered.png"), "--cpu --gather");
  ASSERT_EQ(gathered.exit_code, 0) << gathered.output;
  const CliRun off = render(path("cam.mat"), path("off.png"), "--cpu --exposure off");
  ASSERT_EQ(off.exit_code, 0) << off.output;
  EXPECT_EQ(off.output.find("exposure:"), std::string::npos) << off.output;
  const Rgba8Image a = media::readImage(path("on.png")), b = media::readImage(path("off.png"));
  EXPECT_TRUE(a.pixels == media::readImage(path("gathered.png")).pixels);
  EXPECT_FALSE(a.pixels == b.pixels);
  // The corners' fall-off is divided out: the compensated panorama is brighter on average.
  double sum_on = 0, sum_off = 0;
  for (std::size_t i = 0; i < a.pixels.size(); i += 4)
    if (a.pixels[i + 3] && b.pixels[i + 3]) sum_on += a.pixels[i + 1], sum_off += b.pixels[i + 1];
  EXPECT_GT(sum_on, sum_off);
  EXPECT_NE(runCli("render --exposure on --cam x --rotations y --out z.png").exit_code, 0);
}

// --exposure rgb estimates a gain per channel of each frame: frames whose white balance drifts
// along the pan (red 0.8 -> 1.25, blue 1.25 -> 0.8, green 1) render closer to the clean frames'
// panorama than with one grey gain a frame (auto), and the line gives each channel's range.
// Measured 2026-12-22: auto 24.42 dB, rgb 33.50 dB.
constexpr double kMinRgbGainDb = 5.0;

TEST_F(CliRender, ExposureRgbBalancesColoursThatAutoCannot) {
  ASSERT_EQ(synth("--cpu").exit_code, 0);
  const std::size_t n = io::loadCameraFile(path("cam.mat")).count();
  ASSERT_GE(n, 3u);
  fs::rename(path("cam.mat"), path("clean.mat"));
  std::vector<glm::vec3> gains;
  for (std::size_t k = 0; k < n; ++k) {
    const float t = float(k) / float(n - 1);
    gains.emplace_back(0.8f + 0.45f * t, 1.0f, 1.25f - 0.45f * t);
  }
  media::writeGainsFile(path("wb.txt"), gains);
  ASSERT_EQ(synth("--cpu --gains " + path("wb.txt")).exit_code, 0);
  ASSERT_EQ(render(path("clean.mat"), path("clean.png"), "--cpu --exposure off").exit_code, 0);
  const CliRun grey = render(path("cam.mat"), path("auto.png"), "--cpu --exposure auto");
  ASSERT_EQ(grey.exit_code, 0) << grey.output;
  const CliRun rgb = render(path("cam.mat"), path("rgb.png"), "--cpu --exposure rgb");
  ASSERT_EQ(rgb.exit_code, 0) << rgb.output;
  EXPECT_NE(rgb.output.find("exposure: gains r "), std::string::npos) << rgb.output;
  const Rgba8Image clean = media::readImage(path("clean.png"));
  const double auto_db = test::psnrGainFitted(media::readImage(path("auto.png")), clean);
  const double rgb_db = test::psnrGainFitted(media::readImage(path("rgb.png")), clean);
  std::printf("white balance drift: against the clean panorama auto %.2f dB, rgb %.2f dB\n",
              auto_db, rgb_db);
  EXPECT_GT(rgb_db, auto_db + kMinRgbGainDb);
}

// --blend multiband streams batch by batch like the other blends (the same image as the
// gathered render) and refuses, with one line and no file, what its collapse cannot do:
// banded output and the growing video.
TEST_F(CliRender, MultibandStreamsAndRefusesBandsAndVideo) {
  ASSERT_EQ(synth("--cpu").exit_code, 0);
  const std::string mb = "--blend multiband --exposure off";
  const CliRun streamed = render(path("cam.mat"), path("streamed.png"), mb);
  ASSERT_EQ(streamed.exit_code, 0) << streamed.output;
  EXPECT_NE(streamed.output.find("multiband blend"), std::string::npos) << streamed.output;
  const CliRun gathered = render(path("cam.mat"), path("gathered.png"), mb + " --gather");
  ASSERT_EQ(gathered.exit_code, 0) << gathered.output;
  const Rgba8Image a = media::readImage(path("streamed.png"));
  EXPECT_GT(a.coveredPixels(), 0u);
  EXPECT_TRUE(a.pixels == media::readImage(path("gathered.png")).pixels);
  for (const std::string& extra : {std::string(" --banded"), " --video " + path("grow.mp4")}) {
    const CliRun r = render(path("cam.mat"), path("refused.png"), mb + extra);
    EXPECT_EQ(r.exit_code, 1) << extra << "\n" << r.output;
    EXPECT_NE(r.output.find("ukfpano: error: --blend multiband"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(path("refused.png"))) << extra;
  }
}

TEST_F(CliRender, CpuFlagRunsTheReferenceRenderer) {
  ASSERT_EQ(synth("--cpu").exit_code, 0);
  const CliRun r = render(path("cam.mat"), path("pano.tif"), "--cpu --projection cylindrical");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("CPU reference"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("latitude clamped to +-75.0 deg"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(path("pano.tif")));
}

TEST_F(CliRender, NoVulkanDeviceSaysSoAndPointsToCpu) {
  ASSERT_EQ(synth("--cpu").exit_code, 0);
  const CliRun r = runCli("render --cam " + path("cam.mat") + " --rotations " + path("rot.csv") +
                          " --out " + path("pano.png") + " --width 256 --device 7");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("--device 7 is out of range"), std::string::npos) << r.output;
  const std::string no_driver =
      "VK_DRIVER_FILES=" + path("none.json") + " VK_ICD_FILENAMES=" + path("none.json") + " ";
  const std::string cmd = no_driver + std::string(UKFPANO_CLI) + " render --cam " +
                          path("cam.mat") + " --rotations " + path("rot.csv") + " --out " +
                          path("pano.png") + " --width 256 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  const int status = ::pclose(pipe);
  EXPECT_EQ(WEXITSTATUS(status), 4) << out;
  EXPECT_NE(out.find("--cpu"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(path("pano.png")));
}

TEST_F(CliRender, BadCameraFilesGiveOneClearError) {
  const std::vector<double> ts = {100.0, 100.5};
  std::vector<double> cam_double(240 * 320 * 3 * 2, 0.0);
  test::writeMat(path("double.mat"),
                 {{"cam", MAT_C_DOUBLE, MAT_T_DOUBLE, {240, 320, 3, 2}, cam_double.data()},
                  {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 2}, ts.data()}});
  std::vector<std::uint8_t> rgba(240 * 320 * 4 * 2, 0), big(480 * 640 * 3 * 2, 0);
  test::writeMat(path("four.mat"),
                 {{"cam", MAT_C_UINT8, MAT_T_UINT8, {240, 320, 4, 2}, rgba.data()},
                  {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 2}, ts.data()}});
  test::writeMat(path("big.mat"), {{"cam", MAT_C_UINT8, MAT_T_UINT8, {480, 640, 3, 2}, big.data()},
                                   {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 2}, ts.data()}});
  test::writeMat(path("count.mat"),
                 {{"cam", MAT_C_UINT8, MAT_T_UINT8, {240, 320, 3, 1}, big.data()},
                  {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 2}, ts.data()}});
  const std::vector<double> far_ts = {5000.0, 5000.5};
  test::writeMat(path("late.mat"), {{"cam", MAT_C_UINT8, MAT_T_UINT8, {240, 320, 3, 2}, big.data()},
                                    {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 2}, far_ts.data()}});
  struct Case {
    std::string file, problem;
  };
  for (const Case& c :
       {Case{"double.mat", "'cam' must be uint8"}, Case{"four.mat", "must be H x W x 3 x K"},
        Case{"big.mat", "frames are 640 x 480 but the default pinhole model"},
        Case{"count.mat", "'cam' has 1 frames but 'ts' has 2"},
        Case{"late.mat", "no frame has a rotation"}, Case{"missing.mat", "no such file"}}) {
    const CliRun r = render(path(c.file), path("pano.png"), "--cpu");
    EXPECT_EQ(r.exit_code, 2) << c.file << ": " << r.output;
    EXPECT_NE(r.output.find("ukfpano: error: " + path(c.file) + ": "), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find(c.problem), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(path("pano.png")));
  }
  expectNoTemporaries();
}

TEST_F(CliRender, OutOfRangeSizesAndOutputTypesAreRefused) {
  ASSERT_EQ(synth("--cpu").exit_code, 0);
  struct Case {
    std::string args;
    int code;
    std::string problem;
  };
  for (const Case& c : {Case{"--width 8", 1, "--width"}, Case{"--width 70000", 1, "--width"},
                        Case{"--width 256 --height 100000", 1, "--height"},
                        Case{"--width 256 --lat-max 95", 1, "--lat-max"},
                        Case{"--width 256 --blend average", 1, "--blend"}}) {
    const CliRun r = runCli("render --cam " + path("cam.mat") + " --rotations " + path("rot.csv") +
                            " --out " + path("pano.png") + " --cpu " + c.args);
    EXPECT_EQ(r.exit_code, c.code) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.problem), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(path("pano.png")));
  }
  const CliRun bmp = render(path("cam.mat"), path("pano.bmp"), "--cpu");
  EXPECT_EQ(bmp.exit_code, 2) << bmp.output;
  EXPECT_NE(bmp.output.find("unsupported output type"), std::string::npos) << bmp.output;
  EXPECT_FALSE(fs::exists(path("pano.bmp")));
  expectNoTemporaries();
}

TEST_F(CliRender, VideoGrowsFrameByFrame) {
  ASSERT_EQ(synth().exit_code, 0);
  const CliRun r = render(path("cam.mat"), path("final.png"),
                          "--video " + path("grow.mp4") + " --fps 10 --blend latest");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(11 video frames)"), std::string::npos) << r.output;
  EXPECT_GT(fs::file_size(path("grow.mp4")), 1000u);
  EXPECT_NE(r.output.find("exposure: off (--video"), std::string::npos) << r.output;
  // The streamed final panorama equals the batch render for `latest` (uncompensated, as the
  // video is).
  ASSERT_EQ(render(path("cam.mat"), path("batch.png"), "--blend latest --exposure off").exit_code,
            0);
  EXPECT_EQ(media::readImage(path("final.png")).pixels, media::readImage(path("batch.png")).pixels);
  // The video streams the input batch by batch; gathering every frame first gives the same.
  const CliRun gathered =
      render(path("cam.mat"), path("gathered.png"),
             "--gather --video " + path("grow2.mp4") + " --fps 10 --blend latest");
  ASSERT_EQ(gathered.exit_code, 0) << gathered.output;
  EXPECT_NE(gathered.output.find("(11 video frames)"), std::string::npos) << gathered.output;
  EXPECT_EQ(media::readImage(path("gathered.png")).pixels,
            media::readImage(path("final.png")).pixels);
  const CliRun cpu = render(path("cam.mat"), path("x.png"), "--cpu --video " + path("x.mp4"));
  EXPECT_EQ(cpu.exit_code, 2) << cpu.output;
  EXPECT_NE(cpu.output.find("--video needs the Vulkan renderer"), std::string::npos);
  EXPECT_FALSE(fs::exists(path("x.mp4")));
  expectNoTemporaries();
}

TEST_F(CliRender, JpegPanoramasCarryPhotoSphereMetadata) {
  ASSERT_EQ(synth().exit_code, 0);
  for (const char* extra : {"", "--banded --band-rows 40"}) {
    const CliRun r = render(path("cam.mat"), path("pano.jpg"), extra);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto xmp = test::jpegXmp(path("pano.jpg"));
    ASSERT_TRUE(xmp.has_value()) << extra;
    EXPECT_EQ(test::xmlProblem(*xmp), "");
    for (const char* field :
         {"GPano:ProjectionType=\"equirectangular\"", "GPano:FullPanoWidthPixels=\"256\"",
          "GPano:FullPanoHeightPixels=\"128\"", "GPano:CroppedAreaImageWidthPixels=\"256\"",
          "GPano:CroppedAreaLeftPixels=\"0\"", "GPano:UsePanoramaViewer=\"True\""})
      EXPECT_NE(xmp->find(field), std::string::npos) << field;
    EXPECT_EQ(media::readImage(path("pano.jpg")).width, 256);  // still an ordinary JPEG
  }
  // Cylindrical panoramas are not photo spheres: no GPano claim.
  ASSERT_EQ(render(path("cam.mat"), path("cyl.jpg"), "--projection cylindrical").exit_code, 0);
  EXPECT_FALSE(test::jpegXmp(path("cyl.jpg")).has_value());
}

/// The offset `ukfpano run` finds for the fixture against the UKF's rotations of set 8 (printed
/// to 0.1 ms), smoothed by default. The fixture is rendered from Vicon at +0.120 s, and the
/// smoothed rotations of set 8 fit Vicon best 5-6 ms later (t_vicon = t_imu + 0.005..0.006 s,
/// docs/filter.md, Smoothing), so against the IMU's rotations the frames' offset is about
/// 0.125 s. Measured +0.1246 s (2026-12-22, the gyro integrated by the trapezoid rule; +0.1296 s
/// at each interval's end rate, whose rotations fit Vicon 10 ms later); the causal filter's
/// rotations (`--smooth off`) give +0.1215 s. The bound is 3 ms about 0.125 s.
constexpr double kRunOffsetAgainstImuS = 0.125, kRunOffsetErrorS = 0.003;

/// `run --lens-out` writes a self-calibrated lens; with the lens given (here the default
/// model of 320 x 240 frames) there is none to write: one line, exit 2, no output.
TEST_F(CliRender, RunRefusesLensOutWhenTheLensIsGiven) {
  const auto fixture = test::dataDir() / "synthetic/cam8_jordan_pond_1hz.mat";
  UKFPANO_REQUIRE_DATA(fixture);
  UKFPANO_REQUIRE_DATA(test::imuFile(8));
  const CliRun r =
      runCli("run --imu " + test::imuFile(8).string() + " --cam " + fixture.string() +
             " --time-offset 0.12 --lens-out " + path("lens.yml") + " --out " + path("p.jpg"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("nothing to calibrate"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("p.jpg")));
  EXPECT_FALSE(fs::exists(path("lens.yml")));
}

TEST_F(CliRender, RunGoesFromRawImuAndFramesToAPanorama) {
  const auto fixture = test::dataDir() / "synthetic/cam8_jordan_pond_1hz.mat";
  UKFPANO_REQUIRE_DATA(fixture);
  UKFPANO_REQUIRE_DATA(test::imuFile(8));
  const CliRun r = runCli("run --imu " + test::imuFile(8).string() + " --cam " + fixture.string() +
                          " --vicon " + test::viconFile(8).string() + " --out " + path("p.jpg") +
                          " --report " + path("report.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The exposure stage ran (auto by default) and its model is in the report.
  EXPECT_NE(r.output.find("exposure: gains"), std::string::npos) << r.output;
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(path("report.json")));
  ASSERT_TRUE(report.contains("exposure")) << report.dump(2);
  EXPECT_EQ(report["exposure"]["mode"], "auto");
  EXPECT_EQ(report["exposure"]["gains"].size(), 34u);
  EXPECT_TRUE(report["exposure"]["vignetting"].contains("at_corner"));
  const std::size_t at = r.output.find("time offset: ");
  ASSERT_NE(at, std::string::npos) << r.output;
  // The fixture's clock offset is +0.120 s; estimated against the UKF's rotations here.
  EXPECT_NEAR(std::stod(r.output.substr(at + 13)), kRunOffsetAgainstImuS, kRunOffsetErrorS)
      << r.output;
  for (const char* line : {"frames: 34 of 34 used", "faults: 3", "accuracy vs Vicon",
                           "refine: 34 of 34 frames linked", "stages:"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  EXPECT_TRUE(fs::exists(path("p_rpy.png")));
  ASSERT_TRUE(test::jpegXmp(path("p.jpg")).has_value());
  expectNoTemporaries();
}

/// |offset - 0.120 s| that `align --imu` finds on 10 Hz frames of set 8 with the IMU turned
/// (the UKF's rotations limit it, as for kRunOffsetErrorS). Measured 8.5 ms (+0.1285 s,
/// 2026-12-15; the gyro-against-images offset before it: +0.1241 s); 18 % margin.
constexpr double kTurnedImuOffsetErrorS = 0.010;

TEST_F(CliRender, AlignFindsTheAxesOfAnImuMountedTurned) {
  // Set 8's IMU, calibrated, exported, then stored in the axes of an IMU mounted with
  // R_cam_imu = y,z,x (camera x = IMU y, ...): v_imu = R_cam_imu^T v_cam. Frames synthesised
  // at 10 Hz along Vicon (whose body frame is the camera's) with +0.120 s.
  const auto world_file = test::dataDir() / "worlds/jordan_pond_4096x2048.jpg";
  UKFPANO_REQUIRE_DATA(world_file);
  UKFPANO_REQUIRE_DATA(test::imuFile(8));
  ASSERT_EQ(runCli("export-imu --imu " + test::imuFile(8).string() + " --out " + path("cam.csv"))
                .exit_code,
            0);
  ImuLog imu = io::loadImuCsv(path("cam.csv"));
  const Mat3 R_cam_imu = parseImuToCamera("y,z,x").value();
  for (ImuSample& s : imu) {
    s.gyro_rad_s = R_cam_imu.transpose() * s.gyro_rad_s;
    s.accel_g = R_cam_imu.transpose() * s.accel_g;
  }
  io::writeImuCsv(path("turned.csv"), imu);
  const Rgba8Image world = media::readImage(world_file);
  sim::SynthJob job;
  job.world = &world;
  job.supersample = 1;
  RotationLog vicon = io::loadVicon(test::viconFile(8)).rotations;
  vicon.t.resize(2000);  // the first 20 s: enough motion, a shorter test
  vicon.q_world_body.resize(2000);
  vicon.valid.resize(2000);
  sim::addFramesAlong(job, vicon, 10.0, 0.120);
  io::writeCameraFile(path("cam.mat"), sim::synthesizeCpu(job));

  const CliRun r = runCli("align --cam " + path("cam.mat") + " --imu " + path("turned.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("imu-to-cam: estimated y,z,x"), std::string::npos) << r.output;
  const std::size_t at = r.output.find("\noffset ");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_NEAR(std::stod(r.output.substr(at + 8)), 0.120, kTurnedImuOffsetErrorS) << r.output;
}

TEST_F(CliRender, AlignWarnsWhenThePanLeavesTheImuAxesOpen) {
  // A pan about camera z at a varying rate, an IMU mounted y,z,x (camera z = IMU x): camera
  // z is found, the turn about it is not, and the command says so.
  const Mat3 R_cam_imu = parseImuToCamera("y,z,x").value();
  RotationLog truth;
  ImuLog imu;
  for (int k = 0; k <= 2400; ++k) {
    const double t = 0.005 * k;
    const double yaw = 0.5 * t - 0.3 / 1.7 * std::cos(1.7 * t);
    const Vec3 rate_cam(0, 0, 0.5 + 0.3 * std::sin(1.7 * t));
    truth.t.push_back(t);
    truth.q_world_body.push_back(Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())));
    truth.valid.push_back(true);
    imu.push_back({.t = t,
                   .gyro_rad_s = R_cam_imu.transpose() * rate_cam,
                   .accel_g = R_cam_imu.transpose() * Vec3::UnitZ()});
  }
  io::writeImuCsv(path("imu.csv"), imu);
  const Rgba8Image world = sim::proceduralWorld(1024);
  sim::SynthJob job;
  job.world = &world;
  job.supersample = 1;
  for (double t = 1.0; t <= 11.0; t += 0.1) {
    job.R_world_cam.push_back(render::toMat3(*interpolateRotation(truth, t, 0.1)));
    job.ts.push_back(t);
  }
  const FrameStack fr = sim::synthesizeCpu(job);
  io::writeCameraFile(path("cam.mat"), fr);
  // --search bounds the frame-based offset that follows, which a pure pan leaves weak.
  const CliRun r =
      runCli("align --cam " + path("cam.mat") + " --imu " + path("imu.csv") + " --search 0.2");
  for (const char* line :
       {"imu-to-cam: estimated", "imu-to-cam: warning: the motion constrains camera z (image up)",
        "but not x (optical axis)", "4 mappings fit alike"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
}

TEST_F(CliRender, RefineWritesRotationsAndAReportThatRenderAndRunTake) {
  const auto fixture = test::dataDir() / "synthetic/cam8_jordan_pond_1hz.mat";
  UKFPANO_REQUIRE_DATA(fixture);
  UKFPANO_REQUIRE_DATA(test::imuFile(8));
  const CliRun r =
      runCli("refine --cam " + fixture.string() + " --imu " + test::imuFile(8).string() +
             " --out " + path("refined.csv") + " --report " + path("report.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const RotationLog refined = io::loadRotationCsv(path("refined.csv"));
  EXPECT_GT(refined.size(), 1000u);  // the IMU's timestamps
  std::ifstream in(path("report.json"));
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["frames_linked"].get<int>(), 34) << j.dump(2);
  EXPECT_GT(j["pairs_verified"].get<int>(), 100);
  EXPECT_LT(j["residual_rms_px"]["after"].get<double>(),
            j["residual_rms_px"]["before"].get<double>());
  EXPECT_TRUE(j["frames_left_on_prior"].empty());
  EXPECT_FALSE(j["frames_without_gyro_prior"].empty());  // set 8's stuck gyro
  const std::string offset = std::to_string(j["time_offset_s"].get<double>());
  const CliRun ren =
      runCli("render --cam " + fixture.string() + " --rotations " + path("refined.csv") +
             " --time-offset " + offset + " --out " + path("p.png") + " --width 512");
  ASSERT_EQ(ren.exit_code, 0) << ren.output;
  const CliRun off =
      runCli("run --refine off --imu " + test::imuFile(8).string() + " --cam " + fixture.string() +
             " --time-offset " + offset + " --out " + path("q.png") + " --width 256");
  ASSERT_EQ(off.exit_code, 0) << off.output;
  EXPECT_NE(off.output.find("refine: off"), std::string::npos) << off.output;
  expectNoTemporaries();
}

TEST_F(CliRender, RefineRefusesBadInputWithOneLineAndNoOutput) {
  ASSERT_EQ(synth("--cpu").exit_code, 0);
  const std::string out = path("refined.csv");
  const std::string cam = " --cam " + path("cam.mat") + " --out " + out;
  struct Case {
    std::string args, message;
    int exit_code;
  };
  for (const Case& c : std::vector<Case>{
           {cam, "--rotations", 1},  // frames without a prior
           {cam + " --rotations " + path("rot.csv") + " --time-offset 50", "cover 0 of", 3},
           {cam + " --rotations " + path("rot.csv") + " --cx 900", "does not fit", 2},
           {cam + " --rotations " + path("rot.csv") + " --fx -5", "does not fit", 2},
       }) {
    const CliRun r = runCli("refine" + c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  expectNoTemporaries();
}

TEST_F(CliRender, CameraOptionsRefuseModelsThatDoNotFitTheFrames) {
  ASSERT_EQ(synth("--cpu").exit_code, 0);
  media::writeLensFile(path("vga.yml"), test::wideFisheye(640, 480));
  const std::string out = path("pano.png");
  struct Case {
    std::string args, message;
    int exit_code;
  };
  for (const Case& c : std::vector<Case>{
           {"--fx -5", "focal lengths must be finite and positive", 2},
           {"--fx inf", "focal lengths must be finite and positive", 2},
           {"--fy 0", "focal lengths must be finite and positive", 2},
           {"--cy 240", "principal point", 2},
           {"--lens " + path("vga.yml"), "vga.yml: is for 640 x 480 frames", 2},
           {"--lens " + path("missing.yml"), "missing.yml: no such file", 2},
           {"--lens " + path("vga.yml") + " --fx 200", "excludes", 1},
           {"--lens " + path("vga.yml") + " --camera equiangular", "excludes", 1},
       }) {
    const CliRun r = render(path("cam.mat"), out, "--cpu " + c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  expectNoTemporaries();
}

TEST_F(CliRender, SynthAndRenderTakeAFisheyeLens) {
  media::writeLensFile(path("fisheye.json"), test::wideFisheye(160, 120));
  ASSERT_EQ(synth("--cpu").exit_code, 0);
  const CliRun s = synth("--cpu --lens " + path("fisheye.json"));  // overwrites cam.mat
  ASSERT_EQ(s.exit_code, 0) << s.output;
  EXPECT_NE(s.output.find("fisheye 160 x 120"), std::string::npos) << s.output;
  const FrameStack frames = io::loadCameraFile(path("cam.mat"));
  EXPECT_EQ(frames.width, 160);
  EXPECT_EQ(frames.height, 120);
  const CliRun r =
      render(path("cam.mat"), path("fisheye.png"), "--cpu --lens " + path("fisheye.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // 150 deg wide: 42 deg up and down covered (the pinhole sees 23), the poles not.
  const Rgba8Image pano = media::readImage(path("fisheye.png"));
  EXPECT_EQ(pano.at(128, 64 - 30)[3], 255);
  EXPECT_EQ(pano.at(128, 64 + 30)[3], 255);
  EXPECT_EQ(pano.at(128, 0)[3], 0);
  // Without the lens the same frames do not fit the default camera.
  const CliRun wrong = render(path("cam.mat"), path("wrong.png"), "--cpu");
  EXPECT_EQ(wrong.exit_code, 2) << wrong.output;
}

TEST_F(CliRender, AlignReportsTheFixtureOffsetAndRenderUsesIt) {
  const auto fixture = test::dataDir() / "synthetic/cam8_jordan_pond_1hz.mat";
  UKFPANO_REQUIRE_DATA(fixture);
  const std::string vicon = test::viconFile(8).string();
  const CliRun a = runCli("align --json --cam " + fixture.string() + " --vicon " + vicon);
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto j = nlohmann::json::parse(a.output.substr(a.output.find('{')));
  EXPECT_NEAR(j["offset_s"].get<double>(), 0.120, test::fixture_offset::kMaxErrorS);
  EXPECT_LT(j["uncertainty_s"].get<double>(), test::fixture_offset::kMaxUncertaintyS);
  EXPECT_GT(j["confidence"].get<double>(), test::fixture_offset::kMinConfidence);
  const std::string render_auto =
      "render --time-offset auto --cam " + fixture.string() + " --vicon " + vicon + " --width 512";
  const CliRun r = runCli(render_auto + " --out " + path("p.png"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("time offset: +0.12"), std::string::npos) << r.output;
  // The offset from the digest pass, the panorama a second, streamed pass: the same image as
  // the render that gathers every frame first.
  EXPECT_NE(r.output.find("streamed in"), std::string::npos) << r.output;
  const CliRun g = runCli(render_auto + " --gather --out " + path("g.png"));
  ASSERT_EQ(g.exit_code, 0) << g.output;
  EXPECT_EQ(g.output.find("streamed in"), std::string::npos) << g.output;
  EXPECT_TRUE(media::readImage(path("p.png")).pixels == media::readImage(path("g.png")).pixels);
}

TEST_F(CliRender, AlignRefusesWhenTheCameraDoesNotTurn) {
  RotationLog still;
  for (int i = 0; i <= 300; ++i) {
    still.t.push_back(100.0 + 0.01 * i);
    still.q_world_body.push_back(Quat::Identity());
    still.valid.push_back(true);
  }
  io::writeRotationCsv(path("still.csv"), still);
  ASSERT_EQ(runCli("synth --world " + path("world.png") + " --rotations " + path("still.csv") +
                   " --rate 10 --supersample 1 --cpu --out " + path("still.mat"))
                .exit_code,
            0);
  const CliRun r = runCli("align --cam " + path("still.mat") + " --rotations " + path("still.csv"));
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("does not constrain"), std::string::npos) << r.output;
  const CliRun auto_render =
      runCli("render --time-offset auto --cam " + path("still.mat") + " --rotations " +
             path("still.csv") + " --out " + path("still.png"));
  EXPECT_EQ(auto_render.exit_code, 3) << auto_render.output;
  EXPECT_FALSE(fs::exists(path("still.png")));
}

TEST_F(CliRender, BandedOutputIsTheSameImage) {
  ASSERT_EQ(synth().exit_code, 0);
  ASSERT_EQ(render(path("cam.mat"), path("whole.png")).exit_code, 0);
  const Rgba8Image whole = media::readImage(path("whole.png"));
  for (const char* ext : {".png", ".tif"}) {
    const std::string out = path(std::string("banded") + ext);
    // Bands of 24 rows, regions 100 wide: 6 bands of 3 regions for a 256 x 128 panorama.
    const CliRun r = render(path("cam.mat"), out, "--banded --band-rows 24 --region-width 100");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("band 6/6"), std::string::npos) << r.output;
    const Rgba8Image banded = media::readImage(out);
    EXPECT_EQ(banded.pixels, whole.pixels) << ext;
  }
  const CliRun bad = render(path("cam.mat"), path("no/such/dir/p.png"), "--banded");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  expectNoTemporaries();
}

// The streamed render (the default with a given offset) against the gathered one (--gather),
// from a camera file and from a video of the same frames, whole and banded: the same pixels.
TEST_F(CliRender, StreamedRenderEqualsTheGatheredRender) {
  ASSERT_EQ(synth().exit_code, 0);
  const FrameStack frames = io::loadCameraFile(path("cam.mat"));
  {
    cv::VideoWriter w(path("cam.avi"), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                      5.0, cv::Size(frames.width, frames.height));
    ASSERT_TRUE(w.isOpened());
    cv::Mat bgr;
    for (std::size_t k = 0; k < frames.count(); ++k) {
      const cv::Mat rgba(frames.height, frames.width, CV_8UC4,
                         const_cast<std::uint8_t*>(frames.frame(k)));
      cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
      w.write(bgr);
    }
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {path("cam.mat"), ""},
      {path("cam.mat"), " --banded --band-rows 40"},
      {path("cam.avi"), " --time-offset=-100"}};  // the video's clock starts at 0, the log at 100 s
  for (const auto& [cam, extra] : cases) {
    SCOPED_TRACE(cam + extra);
    const CliRun streamed = render(cam, path("streamed.png"), extra);
    ASSERT_EQ(streamed.exit_code, 0) << streamed.output;
    EXPECT_NE(streamed.output.find("streamed in"), std::string::npos) << streamed.output;
    const CliRun gathered = render(cam, path("gathered.png"), extra + " --gather");
    ASSERT_EQ(gathered.exit_code, 0) << gathered.output;
    EXPECT_EQ(gathered.output.find("streamed in"), std::string::npos) << gathered.output;
    const Rgba8Image a = media::readImage(path("streamed.png"));
    const Rgba8Image b = media::readImage(path("gathered.png"));
    EXPECT_GT(a.coveredPixels(), 0u);
    EXPECT_TRUE(a.pixels == b.pixels) << "images differ";
  }
  expectNoTemporaries();
}

/// Karma end to end (docs/real-recordings.md): one MP4 as both the IMU and the frames, no lens
/// (self-calibrated from the final pan), the clocks taken as the MP4's one timeline.
/// Measured 2026-12-15 with the causal filter's rotations: f 583.9 px (fisheye, from the 18
/// frames of the pan), a strip 102 deg wide, seams 22.9 -> 24.2 dB over 351 pairs (the same
/// through the given 580 px lens), one rotation-inconsistent span, 0.90-12.05 s.
constexpr double kKarmaMinStripDeg = 85.0, kKarmaMaxStripDeg = 120.0;
constexpr std::size_t kKarmaMinSeamPairs = 300;
/// The focal length measured independently on the final pan (data README: about 580 px/rad at
/// the image centre, from 84 px over 8.3 deg) and how far the self-calibrated one may be from
/// it (that measurement is itself good to a few per cent).
constexpr double kKarmaPanFocalPx = 580.0, kKarmaMaxFocalError = 0.05;
/// The refined seams at least this (dB): the given 580 px lens reaches 24.2 dB, the UKF's
/// rotations 22.9.
constexpr double kKarmaMinRefinedSeamsDb = 23.5;
/// The forward flight (data README: the camera held steady for 11 s, then the pan): a
/// rotation-inconsistent span must cover at least this part of it (s, on the MP4 timeline).
constexpr double kKarmaFlightStartS = 1.0, kKarmaFlightEndS = 11.0;

TEST_F(CliRender, KarmaRunSelfCalibratesTheLensFindsTheFlightAndStitchesThePan) {
  const fs::path mp4 = test::dataDir() / "real/gopro_karma/karma.mp4";
  UKFPANO_REQUIRE_DATA(mp4);
  const CliRun r =
      runCli("run --imu " + mp4.string() + " --cam " + mp4.string() +
             " --time-offset 0 --blend latest --width 1024 --out " + path("karma.png") +
             " --report " + path("report.json") + " --lens-out " + path("karma.yml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("imu-to-cam: estimated"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("refine: lens fisheye 854 x 480: f "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("seams: frames 10 apart"), std::string::npos) << r.output;
  std::ifstream in(path("report.json"));
  const auto report = nlohmann::json::parse(in);

  // The lens: from the pan alone, near the focal length measured on it, and the file --lens
  // reads.
  const auto& lens = report["lens"];
  ASSERT_TRUE(lens.is_object()) << report.dump();
  const double focal_px = lens["focal_px"].get<double>();
  EXPECT_LT(std::abs(focal_px / kKarmaPanFocalPx - 1), kKarmaMaxFocalError) << lens.dump();
  EXPECT_GT(lens["t_start_s"].get<double>(), kKarmaFlightEndS) << lens.dump();
  const render::CameraModel written = media::readLensFile(path("karma.yml"));
  EXPECT_EQ(written.kind, render::CameraKind::kFisheye);
  EXPECT_FLOAT_EQ(written.fx, float(focal_px));

  // The forward flight found as a span whose matches fit no rotation.
  bool flight_found = false;
  for (const auto& span : report["rotation_inconsistent_spans"])
    flight_found |= span["t_start_s"].get<double>() <= kKarmaFlightStartS &&
                    span["t_end_s"].get<double>() >= kKarmaFlightEndS;
  EXPECT_TRUE(flight_found) << report["rotation_inconsistent_spans"].dump();

  const auto& seams = report["seams"];
  ASSERT_TRUE(seams["prior"].is_object() && seams["refined"].is_object()) << seams.dump();
  EXPECT_GT(seams["refined"]["psnr_db"].get<double>(), seams["prior"]["psnr_db"].get<double>());
  EXPECT_GT(seams["refined"]["psnr_db"].get<double>(), kKarmaMinRefinedSeamsDb);
  EXPECT_GE(seams["refined"]["pairs"].get<std::size_t>(), kKarmaMinSeamPairs);
  const Rgba8Image pano = media::readImage(path("karma.png"));
  int first = pano.width, last = -1;
  for (int y = 0; y < pano.height; ++y)
    for (int x = 0; x < pano.width; ++x)
      if (pano.at(x, y)[3]) first = std::min(first, x), last = std::max(last, x);
  const double strip_deg = 360.0 * (last - first + 1) / pano.width;
  std::printf("karma: f %.1f px, strip %.1f deg wide, seams %.1f -> %.1f dB, spans %s\n", focal_px,
              strip_deg, seams["prior"]["psnr_db"].get<double>(),
              seams["refined"]["psnr_db"].get<double>(),
              report["rotation_inconsistent_spans"].dump().c_str());
  EXPECT_GT(strip_deg, kKarmaMinStripDeg);
  EXPECT_LT(strip_deg, kKarmaMaxStripDeg);
}

}  // namespace
}  // namespace ukfpano
