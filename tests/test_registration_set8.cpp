// Image registration's accuracy targets on Vicon set 8: the shared 1 Hz fixture and 10 Hz
// synthesised frames, with the UKF as the prior, scored by the harness behind
// `ukfpano bench refine` (bench/), which this program links.
#include <cstdio>
#include <memory>
#include <optional>

#include "test_support.hpp"
#include "ukfpano/align/registration.hpp"
#include "ukfpano/align/time_offset.hpp"
#include "ukfpano/bench/refine_bench.hpp"
#include "ukfpano/render/renderer.hpp"
#include "ukfpano/render/vulkan_error.hpp"

namespace ukfpano::test {
namespace {

using align::refineRotations;

struct Set8Run {
  bench::RegistrationCase c;
  double offset_s = 0;
  align::Registration r = {};
  bench::RegistrationScore score = {};
};

/// The renderer for the PSNR panoramas: Vulkan where there is a device (lavapipe in CI), else
/// the CPU reference (the same math).
std::unique_ptr<render::Renderer> psnrRenderer() {
  try {
    return render::makeRenderer({});
  } catch (const render::NoVulkanDevice&) {
    render::RendererOptions cpu;
    cpu.cpu = true;
    return render::makeRenderer(cpu);
  }
}

/// The offset estimated from the frames and the UKF (unless given), then refined; scored,
/// with PSNR at the frames' own resolution when `psnr`.
Set8Run runSet8(bench::RegistrationCase c, bool psnr, std::optional<double> offset_s = {}) {
  Set8Run run{std::move(c)};
  if (offset_s) {
    run.offset_s = *offset_s;
  } else {
    const auto offset = align::estimateTimeOffset(run.c.frames, run.c.camera, run.c.prior);
    EXPECT_TRUE(offset.ok()) << offset.reason();
    run.offset_s = offset.ok() ? offset->offset_s : 0.0;
  }
  auto r = refineRotations(run.c.frames, run.c.camera, run.c.prior, run.offset_s, run.c.faults);
  EXPECT_TRUE(r.ok()) << r.reason();
  if (!r.ok()) return run;
  run.r = std::move(r).value();
  const std::unique_ptr<render::Renderer> renderer = psnr ? psnrRenderer() : nullptr;
  run.score = bench::scoreRegistration(run.c, run.r, run.offset_s, renderer.get());
  std::printf("%s: %s\nerror %.3f/%.3f -> %.4f/%.4f deg", run.c.name.c_str(),
              run.r.report.summary().c_str(), run.score.prior.mean_deg, run.score.prior.max_deg,
              run.score.refined.mean_deg, run.score.refined.max_deg);
  if (psnr)
    std::printf(", PSNR %.2f -> %.2f dB (truth %.2f)", *run.score.psnr_prior_db,
                *run.score.psnr_refined_db, *run.score.psnr_truth_db);
  std::printf("\n");
  return run;
}

#define UKFPANO_REQUIRE_SET8()                                          \
  UKFPANO_REQUIRE_DATA(dataDir() / "worlds/jordan_pond_4096x2048.jpg"); \
  UKFPANO_REQUIRE_DATA(imuFile(8));                                     \
  UKFPANO_REQUIRE_DATA(viconFile(8))

/// The PSNR targets, at the frames' own resolution (render::nativePanoramaWidth,
/// 1742 x 871 here; docs/registration.md says why). Measured 2026-12-22: fixture UKF 23.9,
/// refined 34.8, Vicon 36.7 dB; 10 Hz UKF 26.5, refined 41.5, Vicon 42.9 dB.
constexpr double kFixturePsnrTargetDb = 33.0, kTenHertzPsnrTargetDb = 40.0;
/// What registration adds at 10 Hz over the UKF's panorama, at least.
constexpr double kTenHertzPsnrGainDb = 10.0;

TEST(RegistrationSet8, SharedFixtureMeetsTheTargets) {
  UKFPANO_REQUIRE_SET8();
  UKFPANO_REQUIRE_DATA(dataDir() / "synthetic/cam8_jordan_pond_1hz.mat");
  const Set8Run run = runSet8(bench::set8Case(dataDir(), std::nullopt), true);
  EXPECT_EQ(run.r.report.frames_linked, 34u);
  EXPECT_LE(run.score.refined.mean_deg, 0.06);  // the targets
  EXPECT_LE(run.score.refined.max_deg, 0.25);
  EXPECT_GE(*run.score.psnr_refined_db, kFixturePsnrTargetDb);
}

TEST(RegistrationSet8, TenHertzMeetsTheTargetsThroughTheStuckGyroAndUnderNoiseAndBlur) {
  UKFPANO_REQUIRE_SET8();
  const bench::RegistrationCase c = bench::set8Case(dataDir(), 10.0);
  bench::RegistrationCase degraded_case = c;
  const Set8Run run = runSet8(c, true);
  EXPECT_GE(run.r.report.frames_linked, run.c.frames.count() - 2);
  EXPECT_LE(run.score.refined.mean_deg, 0.04);  // the targets
  EXPECT_LE(run.score.refined.max_deg, 0.15);
  EXPECT_GE(*run.score.psnr_refined_db, kTenHertzPsnrTargetDb);
  EXPECT_GE(*run.score.psnr_refined_db, *run.score.psnr_prior_db + kTenHertzPsnrGainDb);
  // Every frame inside the IMU's gyro faults (set 8: 29.5-32.4 s, all three axes stuck).
  ASSERT_EQ(run.score.refined.error_deg.size(), run.r.frame_times.size());
  std::size_t in_fault = 0;
  for (std::size_t k = 0; k < run.r.frame_times.size(); ++k)
    for (const FaultInterval& f : run.c.faults)
      if (run.r.frame_times[k] >= f.t_start && run.r.frame_times[k] <= f.t_end) {
        ++in_fault;
        EXPECT_LE(run.score.refined.error_deg[k], 0.2) << "frame " << k;
        break;
      }
  EXPECT_GT(in_fault, 20u);
  EXPECT_GT(run.r.report.frames_in_gyro_faults.size(), 20u);

  // The same frames with Gaussian noise (sigma 5 levels) and a 3-px motion blur, the same offset.
  bench::degradeFrames(degraded_case.frames, 5.0, 3, 11);
  const Set8Run degraded = runSet8(std::move(degraded_case), false, run.offset_s);
  EXPECT_NEAR(degraded.score.refined.mean_deg, run.score.refined.mean_deg, 0.01);
}

}  // namespace
}  // namespace ukfpano::test
