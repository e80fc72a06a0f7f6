#include "bench_render.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "inputs.hpp"
#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/render/panorama.hpp"
#include "ukfpano/render/procedural_world.hpp"
#include "ukfpano/render/synth.hpp"

namespace ukfpano::app {
namespace {

using Clock = std::chrono::steady_clock;

/// A hand-held sweep: yaw turns steadily, pitch and roll wander, so frames overlap their
/// neighbours and cover most of the sphere over 1000 frames.
std::vector<glm::mat3> sweep(int frames) {
  std::vector<glm::mat3> R;
  for (int k = 0; k < frames; ++k) {
    const double s = double(k) / std::max(1, frames - 1);
    const double yaw = 6.0 * M_PI * s, pitch = 0.8 * std::sin(5.0 * M_PI * s),
                 roll = 0.3 * std::sin(17.0 * s);
    const Mat3 m =
        (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
         Eigen::AngleAxisd(roll, Vec3::UnitX()))
            .toRotationMatrix();
    glm::mat3 g;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) g[c][r] = float(m(r, c));
    R.push_back(g);
  }
  return R;
}

struct Timing {
  double median_s, min_s, max_s;
  render::RenderStats stats;  // of the median run
};

template <typename Run>
Timing timeRuns(int repeats, Run run) {
  std::vector<std::pair<double, render::RenderStats>> runs;
  for (int r = 0; r < repeats; ++r) {
    render::RenderStats st;
    const auto t0 = Clock::now();
    run(st);
    runs.emplace_back(std::chrono::duration<double>(Clock::now() - t0).count(), st);
  }
  std::sort(runs.begin(), runs.end(), [](auto& a, auto& b) { return a.first < b.first; });
  return {runs[runs.size() / 2].first, runs.front().first, runs.back().first,
          runs[runs.size() / 2].second};
}

}  // namespace

int runBenchRender(const BenchRenderArgs& a) {
  const render::Rgba8Image world = render::proceduralWorld(4096);
  render::SynthJob s;
  s.camera = render::defaultPinhole();
  s.world = &world;
  s.R_world_cam = sweep(a.frames);
  for (int k = 0; k < a.frames; ++k) s.ts.push_back(k / 30.0);
  s.supersample = 1;
  render::VulkanContext ctx({a.device, false});
  std::fprintf(stderr, "bench render: %d frames of 320x240 from the procedural world on %s\n",
               a.frames, ctx.deviceName().c_str());
  const render::FrameStack frames = render::GpuSynthesizer(ctx).render(s);

  render::CompositeJob job;
  job.pano = {a.width, a.width / 2};
  job.camera = s.camera;
  job.blend = *render::parseBlend(a.blend);
  job.frames = &frames;
  job.R_world_cam = s.R_world_cam;
  for (int k = 0; k < a.frames; ++k) job.frame_index.push_back(std::uint32_t(k));

  render::GpuRenderer gpu(ctx);
  render::RenderStats warm;
  gpu.render(job, job.fullRegion(), &warm);  // warm-up: pipeline compilation, first touch
  const Timing g =
      timeRuns(a.repeats, [&](render::RenderStats& st) { gpu.render(job, job.fullRegion(), &st); });
  std::optional<Timing> c;
  if (a.cpu_repeats > 0)
    c = timeRuns(a.cpu_repeats,
                 [&](render::RenderStats&) { render::renderCpu(job, job.fullRegion()); });

  // Streaming: every frame into a 2048x1024 `latest` panorama, footprint updates only; and
  // with a readback (snapshot) after each frame, as `render --video` does.
  const render::PanoramaSpec stream_pano{2048, 1024};
  auto stream = [&](bool snapshots, std::size_t n) {
    render::Panorama p(ctx, stream_pano, job.camera, render::Blend::kLatest);
    const auto t0 = Clock::now();
    for (std::size_t k = 0; k < n; ++k) {
      p.addFrame(frames.frame(k), job.R_world_cam[k]);
      if (snapshots) p.snapshot();
    }
    return double(n) / std::chrono::duration<double>(Clock::now() - t0).count();
  };
  stream(false, std::min<std::size_t>(20, frames.count()));  // warm-up
  const double stream_fps = stream(false, frames.count());
  const double snapshot_fps = stream(true, std::min<std::size_t>(200, frames.count()));

  const double samples = double(g.stats.samples);
  nlohmann::json out = {{"benchmark", "render"},
                        {"workload",
                         {{"frames", a.frames},
                          {"frame_size", "320x240"},
                          {"panorama", {a.width, a.width / 2}},
                          {"projection", "equirect"},
                          {"camera", "pinhole"},
                          {"blend", a.blend},
                          {"world", "procedural 4096x2048"},
                          {"motion", "3 yaw turns, pitch +-46 deg, roll +-17 deg"}}},
                        {"device", ctx.deviceName()},
                        {"warmup_runs", 1},
                        {"repeats", a.repeats},
                        {"pixel_frame_samples", g.stats.samples},
                        {"gpu",
                         {{"median_s", g.median_s},
                          {"min_s", g.min_s},
                          {"max_s", g.max_s},
                          {"samples_per_s", samples / g.median_s},
                          {"phases_s",
                           {{"bin", g.stats.bin_s},
                            {"upload", g.stats.upload_s},
                            {"gpu", g.stats.gpu_s},
                            {"readback", g.stats.readback_s}}},
                          {"batches", g.stats.batches}}}};
  out["streaming"] = {{"panorama", {2048, 1024}},
                      {"blend", "latest"},
                      {"frames", frames.count()},
                      {"frames_per_s", stream_fps},
                      {"frames_per_s_with_snapshot", snapshot_fps}};
  if (c)
    out["cpu_reference"] = {{"median_s", c->median_s},
                            {"min_s", c->min_s},
                            {"max_s", c->max_s},
                            {"repeats", a.cpu_repeats},
                            {"samples_per_s", samples / c->median_s},
                            {"gpu_speedup", c->median_s / g.median_s}};
  if (a.json) {
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    std::printf(
        "GPU  %d frames -> %dx%d %s: %.3f s median (min %.3f, max %.3f), %.0f M samples/s\n",
        a.frames, a.width, a.width / 2, a.blend.c_str(), g.median_s, g.min_s, g.max_s,
        samples / g.median_s / 1e6);
    std::printf("     phases: bin %.3f s, upload %.3f s, gpu %.3f s, readback %.3f s\n",
                g.stats.bin_s, g.stats.upload_s, g.stats.gpu_s, g.stats.readback_s);
    std::printf(
        "stream %zu frames -> 2048x1024 latest: %.0f frames/s (%.0f with a snapshot each)\n",
        frames.count(), stream_fps, snapshot_fps);
    if (c)
      std::printf("CPU  %.3f s median, %.0f M samples/s; GPU speedup %.1fx\n", c->median_s,
                  samples / c->median_s / 1e6, c->median_s / g.median_s);
  }
  return kExitOk;
}

void addBenchRenderOptions(CLI::App& c, BenchRenderArgs& a) {
  c.add_flag("--json", a.json, "machine-readable output");
  c.add_option("--frames", a.frames, "camera frames")->check(CLI::Range(1, 20000));
  c.add_option("--width", a.width, "panorama width (height = width / 2)")
      ->check(CLI::Range(64, 16384));
  c.add_option("--blend", a.blend, "feather or latest")
      ->check(CLI::IsMember({"feather", "latest"}));
  c.add_option("--repeats", a.repeats, "timed GPU runs after one warm-up")
      ->check(CLI::Range(1, 100));
  c.add_option("--cpu-repeats", a.cpu_repeats, "timed CPU reference runs (0: skip)")
      ->check(CLI::Range(0, 100));
  c.add_option("--device", a.device, "Vulkan device index");
}

}  // namespace ukfpano::app
