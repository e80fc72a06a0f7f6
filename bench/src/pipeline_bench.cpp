#include "ukfpano/bench/pipeline_bench.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/filter/faults.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/frame_source.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/stitch.hpp"

extern char** environ;

namespace ukfpano::bench {
namespace {

using nlohmann::json;

struct ChildRun {
  double wall_s = 0;
  double peak_rss_mb = 0;
};

/// Runs argv to completion, stdout to `stdout_path` (or discarded), stderr discarded; its
/// wall time and peak RSS (wait4's rusage).
ChildRun runChild(const std::vector<std::string>& args, const std::string& stdout_path = "") {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1,
                                   stdout_path.empty() ? "/dev/null" : stdout_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  const auto start = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) throw std::runtime_error("cannot run " + args[0]);
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(args[0] + " " + args[1] + " failed (exit status " +
                             std::to_string(WEXITSTATUS(status)) + ")");
  return {wall, double(usage.ru_maxrss) / 1024.0};  // ru_maxrss is in KiB on Linux
}

json summary(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {{"median", v[v.size() / 2]}, {"min", v.front()}, {"max", v.back()}};
}

}  // namespace

json renderInProcess(const PipelineBenchOptions& o) {
  // Everything `render` does before rendering, untimed.
  FrameStack frames = media::loadFrames(o.cam);
  const render::CameraModel camera = render::defaultPinhole();
  if (frames.width != camera.width || frames.height != camera.height)
    throw io::InputError(o.cam, "bench pipeline takes 320 x 240 frames (the default pinhole)");
  io::ViconLog vicon = io::loadVicon(o.vicon);
  detectViconFaults(vicon.rotations, vicon.matrices);  // as `render --vicon` marks them
  const render::PanoramaSpec pano{o.width, o.width / 2};
  const render::StitchPlan plan = render::planStitch(
      frames, camera, vicon.rotations, {.pano = pano, .time_offset_s = o.time_offset_s});
  render::sharpenFrames(frames, render::kDefaultSharpen);
  render::RendererOptions ro;
  ro.device = o.device;
  const std::unique_ptr<render::Renderer> renderer = render::makeRenderer(ro);
  render::stitch(*renderer, plan.job);  // warm-up: pipelines, first touch of the buffers
  const Stopwatch t;
  const Rgba8Image img = render::stitch(*renderer, plan.job);
  return {{"frames", frames.count()},
          {"frames_rendered", plan.job.size()},
          {"device", renderer->description()},
          {"render_s", t.seconds()}};
}

json pipelineBenchmark(const PipelineBenchOptions& o, const std::function<void(const json&)>& row) {
  std::vector<std::string> common = {"--cam",         o.cam,
                                     "--vicon",       o.vicon,
                                     "--width",       std::to_string(o.width),
                                     "--time-offset", std::to_string(o.time_offset_s)};
  if (o.device) common.insert(common.end(), {"--device", std::to_string(*o.device)});
  // --exposure off: the in-process render has no estimate either (the whole process is to
  // cost only its loading, prefilter and writing over the render).
  std::vector<std::string> whole = {o.program, "render", "--exposure", "off", "--out", o.out};
  whole.insert(whole.end(), common.begin(), common.end());
  std::vector<std::string> inside = {o.program, "bench", "pipeline", "--in-process"};
  inside.insert(inside.end(), common.begin(), common.end());
  const std::string report_path = o.out + ".json";

  json last;
  std::vector<double> render_s, whole_s, ratio, rss_mb;
  for (int i = -1; i < o.repeats; ++i) {  // i = -1: the warm-up pair (file cache, shaders)
    runChild(inside, report_path);
    last = json::parse(std::ifstream(report_path));
    const double r = last["render_s"].get<double>();
    const ChildRun c = runChild(whole);
    if (i < 0) continue;
    render_s.push_back(r);
    whole_s.push_back(c.wall_s);
    ratio.push_back(c.wall_s / r);
    rss_mb.push_back(c.peak_rss_mb);
    if (row) row({{"render_s", r}, {"whole_s", c.wall_s}, {"peak_rss_mb", c.peak_rss_mb}});
  }
  std::filesystem::remove(o.out);
  std::filesystem::remove(report_path);
  return {{"benchmark", "pipeline"},
          {"workload",
           {{"cam", o.cam},
            {"frames", last["frames"]},
            {"frames_rendered", last["frames_rendered"]},
            {"panorama", {o.width, o.width / 2}},
            {"blend", "feather"},
            {"output", "png"}}},
          {"device", last["device"]},
          {"render_s", summary(render_s)},
          {"whole_s", summary(whole_s)},
          {"whole_over_render", summary(ratio)},
          {"whole_peak_rss_mb", summary(rss_mb)}};
}

}  // namespace ukfpano::bench
