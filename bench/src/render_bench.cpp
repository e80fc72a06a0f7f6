#include "ukfpano/bench/render_bench.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/align/photometric.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/render/panorama.hpp"
#include "ukfpano/render/stitch.hpp"
#include "ukfpano/sim/procedural_world.hpp"
#include "ukfpano/sim/synth.hpp"

namespace ukfpano::bench {
namespace {

using nlohmann::json;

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
  int runs;
};

template <typename Run>
Timing timeRuns(int repeats, Run run) {
  std::vector<std::pair<double, render::RenderStats>> runs;
  for (int r = 0; r < repeats; ++r) {
    render::RenderStats st;
    const Stopwatch t0;
    run(st);
    runs.emplace_back(t0.seconds(), st);
  }
  std::sort(runs.begin(), runs.end(), [](auto& a, auto& b) { return a.first < b.first; });
  return {runs[runs.size() / 2].first, runs.front().first, runs.back().first,
          runs[runs.size() / 2].second, repeats};
}

json figures(const Timing& t, double samples) {
  return {{"median_s", t.median_s},
          {"min_s", t.min_s},
          {"max_s", t.max_s},
          {"runs", t.runs},
          {"samples_per_s", samples / t.median_s}};
}

class Bench {
 public:
  Bench(const render::VulkanContext& ctx, int max_frames, render::FrameUpload upload)
      : ctx_(ctx), gpu_(ctx, {.upload = upload}), roofline_(ctx, rooflineOptions(upload)) {
    world_ = sim::proceduralWorld(4096);
    sim::SynthJob s;
    s.camera = render::defaultPinhole();
    s.world = &world_;
    s.R_world_cam = sweep(max_frames);
    for (int k = 0; k < max_frames; ++k) s.ts.push_back(k / 30.0);
    s.supersample = 1;
    frames_ = sim::GpuSynthesizer(ctx).render(s);
    rotations_ = s.R_world_cam;
  }

  render::CompositeJob job(int frames, int width, render::Blend blend) const {
    render::CompositeJob j;
    j.pano = {width, width / 2};
    j.camera = render::defaultPinhole();
    j.blend = blend;
    j.frames = &frames_;
    // Frames spread over the whole sweep, so every count sees the same motion.
    for (int k = 0; k < frames; ++k) {
      const auto i = std::uint32_t(std::size_t(k) * frames_.count() / std::size_t(frames));
      j.frame_index.push_back(i);
      j.R_world_cam.push_back(rotations_[i]);
    }
    return j;
  }

  /// GPU (and roofline, and CPU when `cpu_repeats` > 0) on one workload.
  json measure(const render::CompositeJob& j, int repeats, int cpu_repeats, bool roofline) {
    render::RenderStats warm;
    gpu_.render(j, j.fullRegion(), &warm);  // warm-up: pipeline compilation, first touch
    // Long workloads get fewer repeats: the spread of a 40 s run is not worth minutes.
    const int n = warm.total_s() > 10.0 ? 1 : repeats;
    const Timing g =
        timeRuns(n, [&](render::RenderStats& st) { gpu_.render(j, j.fullRegion(), &st); });
    const double samples = double(g.stats.samples);
    json out = {{"frames", j.size()},
                {"panorama", {j.pano.width, j.pano.height}},
                {"blend", render::toString(j.blend)},
                {"pixel_frame_samples", g.stats.samples},
                {"gpu", figures(g, samples)}};
    out["gpu"]["phases_s"] = {{"bin", g.stats.bin_s},
                              {"upload", g.stats.upload_s},
                              {"gpu", g.stats.gpu_s},
                              {"readback", g.stats.readback_s}};
    out["gpu"]["batches"] = g.stats.batches;
    if (exposure_) out["exposure"] = compensation(j, n, g.median_s);
    if (roofline) {
      roofline_.render(j, j.fullRegion(), &warm);
      const Timing r =
          timeRuns(n, [&](render::RenderStats& st) { roofline_.render(j, j.fullRegion(), &st); });
      out["roofline"] = figures(r, samples);
      out["roofline"]["gpu_fraction_of_roofline"] = r.median_s / g.median_s;
    }
    if (cpu_repeats > 0) {
      const Timing c = timeRuns(cpu_repeats, [&](render::RenderStats& st) {
        render::renderCpu(j, j.fullRegion(), 0, &st);
      });
      out["cpu_reference"] = figures(c, samples);
      out["cpu_reference"]["gpu_speedup"] = c.median_s / g.median_s;
      cpu_rate_ = samples / c.median_s;
    }
    return out;
  }

  /// Streaming into a 2048x1024 `latest` panorama, footprint updates only; and with a readback
  /// after each frame, as `render --video` does.
  json streaming(int frames) {
    const render::CompositeJob j = job(frames, 2048, render::Blend::kLatest);
    auto run = [&](bool snapshots, std::size_t n) {
      render::Panorama p(ctx_, j.pano, j.camera, render::Blend::kLatest);
      const Stopwatch t0;
      for (std::size_t k = 0; k < n; ++k) {
        p.addFrame(frames_.frame(j.frame_index[k]), j.R_world_cam[k]);
        if (snapshots) p.snapshot();
      }
      return double(n) / t0.seconds();
    };
    run(false, std::min<std::size_t>(20, j.size()));  // warm-up
    return {{"panorama", {2048, 1024}},
            {"blend", "latest"},
            {"frames", j.size()},
            {"frames_per_s", run(false, j.size())},
            {"frames_per_s_with_snapshot", run(true, std::min<std::size_t>(200, j.size()))}};
  }

  render::FrameUpload upload() const { return gpu_.upload(); }

  /// Time the exposure compensation too (bench render --exposure auto).
  void setExposure(bool on) { exposure_ = on; }

  /// The compensated render of `j` (log-normal gains, sigma 0.15, and a 35 % corner fall-off)
  /// timed as the plain one, alternating with it so both see the same machine; and the
  /// estimate from the frames (the digest's photometric grids and the solve).
  json compensation(const render::CompositeJob& j, int repeats, double plain_median_s) {
    render::CompositeJob c = j;
    render::setPhotometric(
        c, {.gains = sim::logNormalGains(frames_.count(), 0.15, 1), .vignetting = {-0.35f, 0, 0}});
    render::RenderStats warm;
    gpu_.render(c, c.fullRegion(), &warm);
    std::vector<double> plain, compensated;
    for (int r = 0; r < repeats; ++r) {
      Stopwatch t0;
      gpu_.render(j, j.fullRegion());
      plain.push_back(t0.seconds());
      t0.restart();
      gpu_.render(c, c.fullRegion());
      compensated.push_back(t0.seconds());
    }
    const auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    const Stopwatch t0;
    align::DigestOptions o;
    o.time_offset_levels = false;
    o.features.clear();
    o.photometric_grid = true;
    const align::FrameDigest digest = align::digestFrames(frames_, o);
    const double digest_s = t0.seconds();
    render::MatchedFrames m;
    m.frame_index = j.frame_index;
    m.R_world_cam = j.R_world_cam;
    const auto e = align::estimatePhotometric(digest, m, j.camera);
    json out = {{"gpu_median_s", median(compensated)},
                {"plain_median_s", median(plain)},
                {"plain_median_s_first_series", plain_median_s},
                {"ratio", median(compensated) / median(plain)},
                {"digest_s", digest_s}};
    if (e) {
      out["estimate_s"] = e->report.solve_s;
      out["estimate_pairs_s"] = e->report.pairs_s;
      out["estimate_sample_s"] = e->report.sample_s;
      out["pairs"] = e->report.pairs;
      out["samples"] = e->report.samples;
    } else {
      out["estimate_failed"] = e.reason();
    }
    return out;
  }

  /// CPU samples/s of the last CPU measurement (0 before any).
  double cpuRate() const { return cpu_rate_; }

 private:
  static render::GpuRenderOptions rooflineOptions(render::FrameUpload upload) {
    render::GpuRenderOptions o;
    o.upload = upload;
    o.roofline = true;
    return o;
  }
  const render::VulkanContext& ctx_;
  Rgba8Image world_;
  FrameStack frames_;
  std::vector<glm::mat3> rotations_;
  render::GpuRenderer gpu_, roofline_;
  double cpu_rate_ = 0;
  bool exposure_ = false;
};

}  // namespace

json renderBenchmark(const RenderBenchOptions& a, const std::function<void(const json&)>& row) {
  render::VulkanContext ctx({a.device, false});
  const std::vector<int> sizes = {1024, 2048, 4096, 16384}, counts = {100, 1000, 2000};
  const int max_frames = a.matrix ? counts.back() : a.frames;
  std::fprintf(stderr, "bench render: %d frames of 320x240 from the procedural world on %s\n",
               max_frames, ctx.deviceName().c_str());
  Bench bench(ctx, max_frames, a.upload);
  bench.setExposure(a.exposure);
  json results = json::array();
  auto done = [&](json r) {
    results.push_back(std::move(r));
    if (row) row(results.back());
  };
  if (!a.matrix) {
    // The roofline variant is the feather and latest shader's; multiband has none.
    done(bench.measure(bench.job(a.frames, a.width, a.blend), a.repeats, a.cpu_repeats,
                       a.blend != render::Blend::kMultiband));
  } else {
    for (int w : sizes)
      for (int n : counts)
        for (render::Blend b : {render::Blend::kFeather, render::Blend::kLatest}) {
          const render::CompositeJob j = bench.job(n, w, b);
          // The CPU reference where it takes under a minute (estimated from its last rate).
          int cpu = 0;
          if (a.cpu_repeats > 0) {
            const double guess_s =
                bench.cpuRate() > 0 ? double(n) * w * w / 2 * 0.06 / bench.cpuRate() : 0;
            cpu = guess_s < 60.0 ? 1 : 0;
          }
          done(bench.measure(j, a.repeats, cpu, b == render::Blend::kFeather));
        }
  }
  return {{"benchmark", "render"},
          {"workload",
           {{"frame_size", "320x240"},
            {"projection", "equirect"},
            {"camera", "pinhole"},
            {"world", "procedural 4096x2048"},
            {"motion", "3 yaw turns, pitch +-46 deg, roll +-17 deg"}}},
          {"device", ctx.deviceName()},
          {"upload", render::toString(bench.upload())},
          {"warmup_runs", 1},
          {"repeats", a.repeats},
          {"results", results},
          {"streaming", bench.streaming(std::min(max_frames, 1000))}};
}

}  // namespace ukfpano::bench
