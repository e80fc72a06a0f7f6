#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "inputs.hpp"
#include "refinement.hpp"
#include "render_setup.hpp"
#include "rpy_plot.hpp"
#include "ukfpano/bench/refine_bench.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/io/atomic_file.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/stitch.hpp"
#include "ukfpano/render/vulkan_error.hpp"
#include "ukfpano/sim/imu_simulator.hpp"
#include "ukfpano/sim/procedural_world.hpp"
#include "ukfpano/sim/synth.hpp"

namespace ukfpano::app {
namespace {

struct DemoArgs {
  std::string out_dir = "ukfpano-demo";
  unsigned seed = 1;
  double frame_rate_hz = 10.0;
  int width = 2048;
  std::string smooth = "on";
  BackendOptions backend;
};

/// The GPU renderer, or the CPU reference with a warning when this machine has no Vulkan
/// device: the demo must run anywhere.
std::unique_ptr<render::Renderer> openDemoRenderer(BackendOptions o) {
  try {
    return openRenderer(o);
  } catch (const render::NoVulkanDevice& e) {
    std::fprintf(stderr, "demo: %s\ndemo: falling back to the CPU reference renderer\n", e.what());
    o.cpu = true;
    return openRenderer(o);
  }
}

/// Camera frames of the built-in world along the true motion, stamped on the IMU clock, on
/// the renderer's device when it has one.
FrameStack synthesizeFrames(const RotationLog& truth, const Rgba8Image& world, double rate_hz,
                            const render::Renderer& renderer) {
  sim::SynthJob s;
  s.camera = render::defaultPinhole();
  s.world = &world;
  s.supersample = 2;
  sim::addFramesAlong(s, truth, rate_hz, 0.0);
  if (!renderer.context()) return sim::synthesizeCpu(s);
  return sim::GpuSynthesizer(*renderer.context()).render(s);
}

/// The panorama capture the demo simulates, with the faults the pipeline must survive.
sim::SimulatorOptions demoRecording(unsigned seed) {
  sim::SimulatorOptions o;
  o.seed = seed;
  o.motion = sim::Motion::kPanoramaCapture;
  const std::vector<sim::CaptureRow> rows = sim::panoramaCaptureRows(o);
  // wz stuck at 382 counts for 2 s, as in ESE650 set 4, while the camera tilts from the first
  // row to the second. Masked, the axis is propagated at zero rate: gravity cannot observe
  // heading, so what it misses stays lost, here only hand jitter. Integrated, the stuck
  // 12 counts would add a false 12 deg/s about body z.
  o.stuck_channels = {
      {.channel = kWz, .t_start_s = rows[0].t_turn_end_s + 0.25, .duration_s = 2.0}};
  // A jostle halfway through the third row's turn: 0.5 g sideways for 0.3 s.
  o.linear_bursts = {{.t_start_s = 0.5 * (rows[2].t_turn_start_s + rows[2].t_turn_end_s),
                      .duration_s = 0.3,
                      .peak_accel_world_g = Vec3(0.0, 0.5, 0.0)}};
  return o;
}

int runDemo(const DemoArgs& a) {
  std::error_code ec;
  std::filesystem::create_directories(a.out_dir, ec);
  if (ec) throw io::InputError(a.out_dir, "cannot create output folder: " + ec.message());
  const sim::SimulatorOptions so = demoRecording(a.seed);
  std::fprintf(stderr,
               "demo: simulating a %.0f s panorama capture, raw ESE650-format IMU data (seed %u)\n",
               so.duration_s, a.seed);
  const sim::SimulatedRecording recording = sim::simulateImu(so);
  const PreparedImu imu = prepareImu(recording.raw, so.sensor);
  printFaultSummary("demo: simulated IMU", imu.faults, recording.raw.t.front());
  const FilterParams params;  // shipped
  const FilterResult ukf = runFilter(imu, params, FilterMode::kUkf, smoothingOption(a.smooth));
  const FilterResult pred = runFilter(imu, params, FilterMode::kPredict);
  const RotationLog ukf_log = ukf.asRotationLog();
  const RotationLog pred_log = pred.asRotationLog();
  const auto m_ukf = evaluate(ukf_log, recording.truth);
  const auto m_pred = evaluate(pred_log, recording.truth);
  if (!m_ukf || !m_pred) throw std::runtime_error("demo: evaluation failed");
  const std::filesystem::path dir(a.out_dir);
  io::writeRotationCsv(dir / "rot.csv", ukf_log);
  writeRpyPlot(dir / "rpy.png", "demo: simulated panorama capture",
               {{"truth", &recording.truth},
                {"gyro only", &pred_log, 0, headingRad(m_pred)},
                {"UKF", &ukf_log, 0, headingRad(m_ukf)}},
               recording.raw.t.front());

  const std::unique_ptr<render::Renderer> renderer = openDemoRenderer(a.backend);
  bench::RegistrationCase c;
  c.name = "demo";
  c.camera = render::defaultPinhole();
  c.world = sim::proceduralWorld(2048);
  c.frames = synthesizeFrames(recording.truth, c.world, a.frame_rate_hz, *renderer);
  c.prior = ukf_log;
  c.faults = imu.faults;
  c.truth = recording.truth;
  std::fprintf(stderr, "demo: %zu camera frames of the built-in world at %.0f Hz\n",
               c.frames.count(), a.frame_rate_hz);
  // The frames are stamped on the IMU clock (offset 0); the UKF is the prior.
  const align::Registration reg = refineWithProgress(
      align::digestFrames(c.frames,
                          {.time_offset_levels = false, .features = {align::FeatureSettings{}}}),
      c.camera, c.prior, 0.0, c.faults);
  const bench::RegistrationScore score =
      bench::scoreRegistration(c, reg, 0.0, renderer.get(), a.width);
  io::writeRotationCsv(dir / "rot_refined.csv", reg.rotations);

  // The panorama from the refined rotations, turned into the world image's frame by the one
  // global rotation the estimate is free to have (heading, and the tilt of its gravity).
  RotationLog shown = reg.rotations;
  for (Quat& q : shown.q_world_body) q = score.refined.q_estimate_truth.conjugate() * q;
  FrameStack frames = c.frames;
  render::sharpenFrames(frames, render::kDefaultSharpen);
  const render::CompositeJob job =
      render::planStitch(frames, c.camera, shown,
                         {.pano = {a.width, a.width / 2}, .blend = render::Blend::kFeather})
          .job;
  const Rgba8Image pano = render::stitch(*renderer, job);
  media::writeImage(dir / "panorama.png", pano);
  const double covered = render::sphereCoverage(pano);

  nlohmann::json registration = reportJson(reg);
  registration["frame_error_deg"] = {
      {"ukf", {{"mean", score.prior.mean_deg}, {"max", score.prior.max_deg}}},
      {"refined", {{"mean", score.refined.mean_deg}, {"max", score.refined.max_deg}}}};
  nlohmann::json j = {{"ukf", io::toJson(*m_ukf)},
                      {"smoothing", smoothingName(ukf.smoothing)},
                      {"predict", io::toJson(*m_pred)},
                      {"samples", ukf.t.size()},
                      {"faults", io::toJson(imu.faults)},
                      {"registration", registration},
                      {"panorama",
                       {{"frames", job.size()},
                        {"size", {a.width, a.width / 2}},
                        {"renderer", renderer->description()},
                        {"covered_fraction", covered},
                        {"psnr_vs_world_db",
                         {{"ukf", *score.psnr_prior_db},
                          {"refined", *score.psnr_refined_db},
                          {"true_rotations", *score.psnr_truth_db}}}}}};
  io::writeTextAtomically(dir / "metrics.json", j.dump(2) + "\n");
  std::printf("UKF%s: geodesic mean %.2f deg (gyro only %.2f deg) over %zu samples\n",
              ukf.smoothing == Smoothing::kRts ? " smoothed" : "", m_ukf->geodesic_mean_deg,
              m_pred->geodesic_mean_deg, ukf.t.size());
  std::printf("registration: %s\n", reg.report.summary().c_str());
  std::printf(
      "frame rotations: UKF %.3f deg -> refined %.3f deg mean error (max %.3f -> %.3f), one "
      "global rotation removed\n",
      score.prior.mean_deg, score.refined.mean_deg, score.prior.max_deg, score.refined.max_deg);
  std::printf(
      "panorama: %zu frames, %.1f %% of the sphere covered; PSNR against the world: UKF "
      "rotations %.1f dB -> refined %.1f dB (true rotations %.1f dB)\n",
      job.size(), 100.0 * covered, *score.psnr_prior_db, *score.psnr_refined_db,
      *score.psnr_truth_db);
  std::printf("wrote %s, %s, %s, %s, %s\n", (dir / "panorama.png").c_str(),
              (dir / "rot.csv").c_str(), (dir / "rot_refined.csv").c_str(),
              (dir / "rpy.png").c_str(), (dir / "metrics.json").c_str());
  return kExitOk;
}

}  // namespace

Action addDemoCommand(CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* c = app.add_subcommand(
      "demo",
      "Run the whole pipeline on built-in simulated data: IMU, UKF, camera frames, image "
      "registration, panorama");
  c->add_option("--out-dir", args->out_dir,
                "where to write panorama.png, rot.csv, rot_refined.csv, rpy.png, metrics.json");
  c->add_option("--seed", args->seed, "simulation seed");
  addSmoothOption(*c, args->smooth);
  c->add_option("--frame-rate", args->frame_rate_hz, "camera frames per second")
      ->check(CLI::Range(0.1, 100.0));
  c->add_option("--width", args->width, "panorama width (height = width / 2)")
      ->check(CLI::Range(64, 16384));
  args->backend.addOptions(*c);
  return [args] { return runDemo(*args); };
}

}  // namespace ukfpano::app
