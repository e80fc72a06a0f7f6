// `ukfpano bench estimate|render`: options and printing; the harnesses are in bench/.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "commands.hpp"
#include "inputs.hpp"
#include "ukfpano/bench/estimate_bench.hpp"
#include "ukfpano/bench/pipeline_bench.hpp"
#include "ukfpano/bench/refine_bench.hpp"
#include "ukfpano/bench/render_bench.hpp"

namespace ukfpano::app {
namespace {

using nlohmann::json;

struct BenchArgs {
  bool json = false;
  bench::EstimateBenchOptions estimate;
  std::string ese650, imu;
  bench::RenderBenchOptions render;
  std::string blend = "feather";
  std::string upload = "auto";
  std::string exposure = "off";
  bench::RefineBenchOptions refine;
  bench::PipelineBenchOptions pipeline;
  bool in_process = false;
  std::string data = std::getenv("UKFPANO_DATA") ? std::getenv("UKFPANO_DATA") : "../shared/data";
  bool no_fixture = false, no_psnr = false;
};

void printEstimateRow(const json& r) {
  std::printf(
      "%-22s %-18s %10zu samples  %12.0f samples/s (min %.0f, max %.0f), %.0f per CPU second\n",
      r["workload"].get<std::string>().c_str(), r["variant"].get<std::string>().c_str(),
      r["samples"].get<std::size_t>(), r["samples_per_s_median"].get<double>(),
      r["samples_per_s_min"].get<double>(), r["samples_per_s_max"].get<double>(),
      r["samples_per_cpu_s_median"].get<double>());
}

void printRenderRow(const json& r) {
  std::printf("%5zu frames -> %5dx%-5d %-7s GPU %8.3f s (%4.0f M samples/s)",
              r["frames"].get<std::size_t>(), r["panorama"][0].get<int>(),
              r["panorama"][1].get<int>(), r["blend"].get<std::string>().c_str(),
              r["gpu"]["median_s"].get<double>(), r["gpu"]["samples_per_s"].get<double>() / 1e6);
  if (r.contains("roofline"))
    std::printf("  roofline %.3f s (GPU path at %.0f %% of it)",
                r["roofline"]["median_s"].get<double>(),
                100.0 * r["roofline"]["gpu_fraction_of_roofline"].get<double>());
  if (r.contains("cpu_reference"))
    std::printf("  CPU %.2f s (GPU %.1fx)", r["cpu_reference"]["median_s"].get<double>(),
                r["cpu_reference"]["gpu_speedup"].get<double>());
  if (r.contains("exposure")) {
    const json& e = r["exposure"];
    std::printf("\n  exposure compensation: GPU %.3f s against %.3f s alternating (%+.1f %%)",
                e["gpu_median_s"].get<double>(), e["plain_median_s"].get<double>(),
                100.0 * (e["ratio"].get<double>() - 1.0));
    if (e.contains("estimate_s"))
      std::printf(
          "; estimate: grids %.2f s, estimate %.2f s (pairs %.2f s, samples %.2f s; %zu pairs, "
          "%zu samples)",
          e["digest_s"].get<double>(), e["estimate_s"].get<double>(),
          e["estimate_pairs_s"].get<double>(), e["estimate_sample_s"].get<double>(),
          e["pairs"].get<std::size_t>(), e["samples"].get<std::size_t>());
  }
  std::printf("\n");
}

int runBenchEstimate(const BenchArgs& a) {
  bench::EstimateBenchOptions o = a.estimate;
  o.ese650 = a.ese650;
  o.imu = a.imu;
  const json report = bench::estimateBenchmark(o, a.json ? nullptr : printEstimateRow);
  if (a.json) std::printf("%s\n", report.dump(2).c_str());
  return kExitOk;
}

int runBenchRender(const BenchArgs& a) {
  bench::RenderBenchOptions o = a.render;
  o.blend = *render::parseBlend(a.blend);
  o.upload = *render::parseFrameUpload(a.upload);
  o.exposure = a.exposure == "auto";
  const json report = bench::renderBenchmark(o, a.json ? nullptr : printRenderRow);
  if (a.json) {
    std::printf("%s\n", report.dump(2).c_str());
    return kExitOk;
  }
  const json& s = report["streaming"];
  std::printf("stream %zu frames -> 2048x1024 latest: %.0f frames/s (%.0f with a snapshot each)\n",
              s["frames"].get<std::size_t>(), s["frames_per_s"].get<double>(),
              s["frames_per_s_with_snapshot"].get<double>());
  return kExitOk;
}

void printRefineRow(const json& r) {
  const json& st = r["stages_s"];
  const json& e = r["error_deg"];
  std::printf(
      "%-12s %4zu frames, %zu linked, %zu/%zu pairs: refine %.2f s (pairs %.2f, detect %.2f, "
      "match %.2f, verify %.2f, solve %.2f; time offset %.2f s)\n"
      "             error at frame times %.3f/%.3f deg -> %.3f/%.3f deg (mean/max, gauge-free)",
      r["name"].get<std::string>().c_str(), r["frames"].get<std::size_t>(),
      r["frames_registered"].get<std::size_t>(), r["pairs_verified"].get<std::size_t>(),
      r["pairs_tried"].get<std::size_t>(), r["refine_s"].get<double>(), st["pairs"].get<double>(),
      st["detect"].get<double>(), st["match"].get<double>(), st["verify"].get<double>(),
      st["solve"].get<double>(), st["time_offset"].get<double>(), e["prior_mean"].get<double>(),
      e["prior_max"].get<double>(), e["mean"].get<double>(), e["max"].get<double>());
  if (r.contains("psnr_db"))
    std::printf(", PSNR at %dx%d %.1f -> %.1f dB (truth rotations %.1f dB)",
                r["psnr_db"]["width"].get<int>(), r["psnr_db"]["height"].get<int>(),
                r["psnr_db"]["prior"].get<double>(), r["psnr_db"]["refined"].get<double>(),
                r["psnr_db"]["truth"].get<double>());
  std::printf("\n");
}

int runBenchRefine(const BenchArgs& a) {
  bench::RefineBenchOptions o = a.refine;
  o.data = a.data;
  o.fixture = !a.no_fixture;
  o.psnr = !a.no_psnr;
  const json report = bench::refineBenchmark(o, a.json ? nullptr : printRefineRow);
  if (a.json) std::printf("%s\n", report.dump(2).c_str());
  return kExitOk;
}

int runBenchPipeline(const BenchArgs& a) {
  bench::PipelineBenchOptions o = a.pipeline;
  if (a.in_process) {
    std::printf("%s\n", bench::renderInProcess(o).dump().c_str());
    return kExitOk;
  }
  o.program = std::filesystem::read_symlink("/proc/self/exe").string();
  if (o.out.empty())
    o.out = (std::filesystem::temp_directory_path() /
             ("ukfpano_bench_pipeline_" + std::to_string(::getpid()) + ".png"))
                .string();
  const std::function<void(const json&)> print_pair = [](const json& r) {
    std::printf("render in process %.2f s, whole process %.2f s (%.2fx), peak RSS %.0f MB\n",
                r["render_s"].get<double>(), r["whole_s"].get<double>(),
                r["whole_s"].get<double>() / r["render_s"].get<double>(),
                r["peak_rss_mb"].get<double>());
  };
  const json report = bench::pipelineBenchmark(o, a.json ? nullptr : print_pair);
  if (a.json) {
    std::printf("%s\n", report.dump(2).c_str());
    return kExitOk;
  }
  const json& w = report["workload"];
  std::printf(
      "%zu frames (%zu rendered) -> %dx%d feather PNG on %s: render %.2f s, whole process %.2f s "
      "(median of %d pairs; ratio %.2fx, %.2f-%.2f), peak RSS %.0f MB\n",
      w["frames"].get<std::size_t>(), w["frames_rendered"].get<std::size_t>(),
      w["panorama"][0].get<int>(), w["panorama"][1].get<int>(),
      report["device"].get<std::string>().c_str(), report["render_s"]["median"].get<double>(),
      report["whole_s"]["median"].get<double>(), o.repeats,
      report["whole_over_render"]["median"].get<double>(),
      report["whole_over_render"]["min"].get<double>(),
      report["whole_over_render"]["max"].get<double>(),
      report["whole_peak_rss_mb"]["median"].get<double>());
  return kExitOk;
}

}  // namespace

Action addBenchCommand(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks (figures, not tests)");
  bench->require_subcommand(1);
  CLI::App* est = bench->add_subcommand("estimate", "UKF and prediction throughput, one core");
  est->add_flag("--json", a->json, "machine-readable output");
  est->add_option("--samples", a->estimate.samples, "length of the simulated recording")
      ->check(CLI::Range(1e3, 1e8));
  est->add_option("--ese650", a->ese650, "dataset folder (ese650/): also time imuRaw1-13")
      ->check(CLI::ExistingDirectory);
  est->add_option("--smooth-samples", a->estimate.smooth_samples,
                  "samples of the simulated recording the smoothed variants time (memory)")
      ->check(CLI::Range(1e3, 1e8));
  est->add_option("--imu", a->imu,
                  std::string("also time this recording, filtered whole (every variant): ") +
                      kImuFormatsHelp)
      ->check(CLI::ExistingFile);
  est->add_option("--repeats", a->estimate.repeats, "timed runs after one warm-up")
      ->check(CLI::Range(1, 100));
  CLI::App* ren = bench->add_subcommand(
      "render", "Stitching throughput: GPU path and CPU reference on the same frames");
  bench::RenderBenchOptions& r = a->render;
  ren->add_flag("--json", a->json, "machine-readable output");
  ren->add_option("--frames", r.frames, "camera frames")->check(CLI::Range(1, 20000));
  ren->add_option("--width", r.width, "panorama width (height = width / 2)")
      ->check(CLI::Range(64, 16384));
  ren->add_option("--blend", a->blend, "feather, latest or multiband")
      ->check(CLI::IsMember({"feather", "latest", "multiband"}));
  ren->add_option("--repeats", r.repeats, "timed GPU runs after one warm-up")
      ->check(CLI::Range(1, 100));
  ren->add_option("--cpu-repeats", r.cpu_repeats, "timed CPU reference runs (0: skip)")
      ->check(CLI::Range(0, 100));
  ren->add_flag("--matrix", r.matrix,
                "sizes 1024, 2048, 4096, 16384 x 100, 1000, 2000 frames x both blends (CPU where "
                "under 1 min)");
  ren->add_option("--device", r.device, "Vulkan device index")->check(CLI::NonNegativeNumber);
  ren->add_option("--exposure", a->exposure,
                  "auto: also time the exposure compensation and its estimate; off (default)")
      ->check(CLI::IsMember({"auto", "off"}));
  ren->add_option("--upload", a->upload,
                  "how frames reach the GPU: auto (default), host-visible or staged")
      ->check(CLI::IsMember({"auto", "host-visible", "staged"}));
  CLI::App* ref = bench->add_subcommand(
      "refine", "Image registration on Vicon set 8: stage times, error and PSNR against Vicon");
  ref->add_flag("--json", a->json, "machine-readable output");
  ref->add_option("--data", a->data, "dataset folder (default: $UKFPANO_DATA or ../shared/data)")
      ->check(CLI::ExistingDirectory);
  ref->add_option("--rate", a->refine.rates_hz, "synthesised frame rates (repeatable; default 10)")
      ->check(CLI::Range(0.1, 100.0));
  ref->add_flag("--no-fixture", a->no_fixture, "skip the shared 1 Hz fixture");
  ref->add_flag("--no-psnr", a->no_psnr, "skip the panoramas (errors and times only)");
  ref->add_option("--threads", a->refine.threads, "worker threads (0: one per core)")
      ->check(CLI::Range(0u, 256u));
  ref->add_flag("--cpu", a->refine.renderer.cpu, "CPU reference renderer for the PSNR panoramas");
  ref->add_option("--width", a->refine.width,
                  "width of the PSNR panoramas (height = width / 2; default: the frames' "
                  "own resolution, 2 pi fx)")
      ->check(CLI::Range(64, 16384));
  ref->add_option("--sharpen", a->refine.sharpen, "their interpolation prefilter amount")
      ->check(CLI::Range(0.0, 0.45));
  ref->add_option("--images", a->refine.images_dir,
                  "write the panoramas (truth, UKF, refined rotations) and crops here");
  CLI::App* pipe = bench->add_subcommand(
      "pipeline",
      "The whole `render` process against the in-process render of the same frames, side by "
      "side");
  bench::PipelineBenchOptions& p = a->pipeline;
  pipe->add_flag("--json", a->json, "machine-readable output");
  pipe->add_option("--cam", p.cam, "camera frames of 320 x 240 (camN.mat, a video, a folder)")
      ->required()
      ->check(CLI::ExistingPath);
  pipe->add_option("--vicon", p.vicon, "Vicon rotations viconRotN.mat")
      ->required()
      ->check(CLI::ExistingFile);
  pipe->add_option("--time-offset", p.time_offset_s, "camera clock offset in seconds");
  pipe->add_option("--width", p.width, "panorama width (height = width / 2)")
      ->check(CLI::Range(64, 16384));
  pipe->add_option("--repeats", p.repeats, "alternating pairs after one warm-up pair")
      ->check(CLI::Range(1, 100));
  pipe->add_option("--out", p.out, "the child's panorama (default: a temporary, removed)");
  pipe->add_option("--device", p.device, "Vulkan device index")->check(CLI::NonNegativeNumber);
  pipe->add_flag("--in-process", a->in_process,
                 "only the in-process render, as JSON (what the benchmark runs as its child)");
  return [a, est, ren, pipe] {
    if (est->parsed()) return runBenchEstimate(*a);
    if (ren->parsed()) return runBenchRender(*a);
    if (pipe->parsed()) return runBenchPipeline(*a);
    return runBenchRefine(*a);
  };
}

}  // namespace ukfpano::app
