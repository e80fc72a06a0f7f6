#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mat_writer.hpp"
#include "test_support.hpp"

namespace ukfpano {
namespace {
namespace fs = std::filesystem;

TEST_F(Cli, BadImuInputsGiveOneClearErrorAndNoOutput) {
  test::writeImuMat(path("dup.mat"), 3, {1.0, 1.01, 1.01});
  std::ofstream(path("empty.mat")).close();
  std::ofstream(path("in_bad.csv")) << "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0,1,0,0,0,0,9.8\n";
  struct Case {
    std::string file, problem;
  };
  for (const Case& c :
       {Case{path("missing.mat"), "no such file"}, Case{path("dup.mat"), "(duplicate)"},
        Case{path("empty.mat"), "empty file"}, Case{path("in_bad.csv"), "time duplicates"}}) {
    const CliRun r = runCli("estimate --imu " + c.file + " --out " + path("rot.csv") +
                            " --metrics " + path("m.json"));
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("ukfpano: error: " + c.file + ": "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.problem), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(path("rot.csv")));
    EXPECT_FALSE(fs::exists(path("m.json")));
  }
  expectNoTemporaries();
}

TEST_F(Cli, BadViconLeavesNoPartialOutput) {
  test::writeImuMat(path("imu.mat"), 300);
  const CliRun r = runCli("estimate --imu " + path("imu.mat") + " --vicon " + path("nope.mat") +
                          " --out " + path("rot.csv"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("nope.mat: no such file"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("rot.csv")));
}

TEST_F(Cli, UsageErrorsExitWithOne) {
  EXPECT_EQ(runCli("estimate --out x.csv").exit_code, 1);
  EXPECT_EQ(runCli("estimate --imu a.mat --out x.csv --mode fast").exit_code, 1);
  EXPECT_EQ(runCli("estimate --imu a.mat --out x.csv --smooth maybe").exit_code, 1);
  // --smooth goes with an IMU source only (other rotation sources are not filtered).
  EXPECT_EQ(runCli("render --vicon v.mat --cam c.mat --out p.png --smooth off").exit_code, 1);
  EXPECT_EQ(runCli("frobnicate").exit_code, 1);
}

TEST_F(Cli, ImuToCamRefusesWhatIsNoRotationWithAUsageError) {
  const std::pair<const char*, const char*> bad[] = {
      {"z,-x,y", "mirror"},  {"x,x,z", "twice"},    {"x,y", "three"},
      {"1,0,0,0.9", "norm"}, {"q,w,e,r", "signed"}, {"1,2,3,four", "number"}};
  // Every refusal on run; the parse is shared, so one each on the other commands.
  for (const char* command : {"run", "align", "refine", "render"}) {
    for (const auto& [value, why] : bad) {
      if (std::string(command) != "run" && value != bad[0].first) continue;
      const std::string out = path(std::string(command) + ".out");
      const CliRun r = runCli(std::string(command) + " --imu a.mat --cam c.mat --out " + out +
                              " --imu-to-cam " + value);
      EXPECT_EQ(r.exit_code, 1) << command << " " << value << "\n" << r.output;
      EXPECT_NE(r.output.find(why), std::string::npos) << command << " " << value << "\n"
                                                       << r.output;
      EXPECT_FALSE(fs::exists(out));
    }
  }
  // Only with an IMU: other rotation sources are already in the camera frame.
  const CliRun r = runCli("align --vicon v.mat --cam c.mat --imu-to-cam y,z,x");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("requires --imu"), std::string::npos) << r.output;
}

TEST_F(Cli, EstimateWritesRotationCsvOnFlatRecording) {
  test::writeImuMat(path("imu.mat"), 300);
  const CliRun r = runCli("estimate --imu " + path("imu.mat") + " --out " + path("rot.csv") +
                          " --metrics " + path("m.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(path("rot.csv"));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,qw,qx,qy,qz");
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 300);
  EXPECT_TRUE(fs::exists(path("m.json")));
}

// The demo at 2 frames per second and 512 wide: the same pipeline at a fifth of the work, for
// the sanitizer stage (the full demo is labelled slow). Measured with the smoothed UKF (the
// default): UKF 24.6 dB, refined 35.0 dB (25.2 and 36.9 dB with --smooth off).
TEST_F(Cli, DemoRunsAtALowFrameRate) {
  const CliRun r = runCli("demo --frame-rate 2 --width 512 --out-dir " + path("demo"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir_ / "demo" / "metrics.json");
  const auto metrics = nlohmann::json::parse(in);
  const auto& psnr = metrics["panorama"]["psnr_vs_world_db"];
  EXPECT_GT(psnr["refined"].get<double>(), psnr["ukf"].get<double>() + 8.0);
  EXPECT_EQ(metrics["registration"]["frames_linked"].get<int>(), 120);
}

TEST_F(Cli, DemoRunsWithoutInputFiles) {
  const CliRun r = runCli("demo --out-dir " + path("demo"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"panorama.png", "rot.csv", "rot_refined.csv", "rpy.png", "metrics.json"})
    EXPECT_TRUE(fs::exists(dir_ / "demo" / f)) << f;
  // Stitched with the smoothed filter's rotations (about 2 deg off), the panorama still
  // matches the built-in world (24.1 dB); a convention error anywhere in the chain (axes,
  // panorama layout, clock) misplaces the content and falls far below the bound. Registered
  // from the frames, it gains 10 dB (measured 35.0 dB; the true rotations give 42.6 dB).
  std::ifstream in(dir_ / "demo" / "metrics.json");
  const auto metrics = nlohmann::json::parse(in);
  const auto& psnr = metrics["panorama"]["psnr_vs_world_db"];
  EXPECT_GT(psnr["ukf"].get<double>(), 22.0);
  EXPECT_GT(psnr["refined"].get<double>(), psnr["ukf"].get<double>() + 8.0);
  EXPECT_GT(psnr["true_rotations"].get<double>(), psnr["refined"].get<double>());
  EXPECT_NE(r.output.find("PSNR against the world: UKF rotations"), std::string::npos) << r.output;
  EXPECT_GT(metrics["panorama"]["frames"].get<int>(), 500);
  // Fraction of the sphere covered, measured 0.988: the capture's rows reach +-81 deg, so
  // only the polar caps stay empty. A 1 deg gap between two rows would cost about 0.007.
  constexpr double kMinCoveredFraction = 0.98;
  EXPECT_GT(metrics["panorama"]["covered_fraction"].get<double>(), kMinCoveredFraction);
  // The one fault injected, wz stuck for 2 s, is found, and the capture raises no other.
  const auto& faults = metrics["faults"];
  ASSERT_EQ(faults.size(), 1u) << faults.dump();
  EXPECT_EQ(faults[0]["channel"], "wz");
  EXPECT_EQ(faults[0]["kind"], "flat_line");
  EXPECT_NEAR(faults[0]["t_end"].get<double>() - faults[0]["t_start"].get<double>(), 2.0, 0.03);
}

TEST_F(Cli, EstimateOnRealDataReportsFaultsAndAccuracy) {
  UKFPANO_REQUIRE_DATA(test::imuFile(4));
  const CliRun r = runCli("estimate --imu " + test::imuFile(4).string() + " --vicon " +
                          test::viconFile(4).string() + " --out " + path("rot.csv") +
                          " --metrics " + path("m.json") + " --plot " + path("rpy.png"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wz       flat_line"), std::string::npos) << r.output;
  std::ifstream in(path("m.json"));
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* key :
       {"geodesic_mean_deg", "geodesic_rms_deg", "roll_rms_deg", "pitch_rms_deg", "yaw_rms_deg",
        "tilt_mean_deg", "heading_mean_deg", "faults", "flat_line"})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  EXPECT_GT(fs::file_size(path("rpy.png")), 10000u);
  // A whole file is smoothed by default; --smooth off gives the causal filter, whose tilt
  // error is larger.
  const auto smoothed = nlohmann::json::parse(json);
  EXPECT_EQ(smoothed["smoothing"], "rts");
  const CliRun off = runCli("estimate --imu " + test::imuFile(4).string() + " --vicon " +
                            test::viconFile(4).string() + " --smooth off --out " +
                            path("rot_off.csv") + " --metrics " + path("m_off.json"));
  ASSERT_EQ(off.exit_code, 0) << off.output;
  std::ifstream in_off(path("m_off.json"));
  const auto causal = nlohmann::json::parse(in_off);
  EXPECT_EQ(causal["smoothing"], "off");
  EXPECT_LT(smoothed["tilt_mean_deg"].get<double>(), causal["tilt_mean_deg"].get<double>());
}

}  // namespace
}  // namespace ukfpano
