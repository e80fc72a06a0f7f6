#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "alignment.hpp"
#include "commands.hpp"
#include "inputs.hpp"
#include "ukfpano/io/cam_file.hpp"

namespace ukfpano::app {

AlignmentOutcome alignFrames(const render::FrameStack& frames, const render::CameraModel& camera,
                             const RotationLog& log, double search_s) {
  render::AlignmentOptions o;
  o.search_s = search_s;
  const auto t0 = std::chrono::steady_clock::now();
  AlignmentOutcome out{render::estimateTimeOffset(frames, camera, log, o), 0.0};
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

double autoTimeOffset(const render::FrameStack& frames, const render::CameraModel& camera,
                      const RotationLog& log, double search_s) {
  const AlignmentOutcome a = alignFrames(frames, camera, log, search_s);
  if (!a.result.ok)
    throw AlignmentRefused("cannot estimate the camera time offset: " + a.result.reason);
  std::fprintf(stderr,
               "time offset: %+.4f s +- %.1f ms (confidence %.2f, %zu frame pairs, %.1f s)\n",
               a.result.offset_s, 1e3 * a.result.uncertainty_s, a.result.confidence, a.result.pairs,
               a.seconds);
  return a.result.offset_s;
}

std::string timeOffsetValidator(const std::string& value) {
  if (value == "auto") return "";
  try {
    std::size_t used = 0;
    const double v = std::stod(value, &used);
    if (used == value.size() && std::abs(v) <= 3600.0) return "";
  } catch (const std::exception&) {
  }
  return "must be a number of seconds in [-3600, 3600] or auto";
}

namespace {

struct AlignArgs {
  std::string cam;
  RotationSource source;
  CameraOptions camera;
  double search_s = 1.0;
  bool json = false;
};

int runAlign(const AlignArgs& a) {
  render::FrameStack frames = toFrameStack(io::loadCameraFile(a.cam));
  const render::CameraModel camera = a.camera.model(frames.width, frames.height, a.cam);
  const RotationLog log = a.source.load();
  const AlignmentOutcome o = alignFrames(frames, camera, log, a.search_s);
  const render::AlignmentResult& r = o.result;
  if (a.json) {
    nlohmann::json j = {{"offset_s", r.offset_s},
                        {"uncertainty_s", r.uncertainty_s},
                        {"confidence", r.confidence},
                        {"pairs", r.pairs},
                        {"evaluations", r.evaluations},
                        {"time_s", o.seconds},
                        {"ok", r.ok}};
    if (!r.ok) j["reason"] = r.reason;
    std::printf("%s\n", j.dump(2).c_str());
  }
  if (!r.ok) {
    std::fprintf(stderr, "ukfpano: error: cannot estimate the camera time offset: %s\n",
                 r.reason.c_str());
    return kExitNumerical;
  }
  if (!a.json)
    std::printf(
        "offset %+.4f s +- %.1f ms (confidence %.2f; %zu frame pairs, %zu evaluations, "
        "%.1f s): frame ts was captured at ts - offset\n",
        r.offset_s, 1e3 * r.uncertainty_s, r.confidence, r.pairs, r.evaluations, o.seconds);
  return kExitOk;
}

}  // namespace

Action addAlignCommand(CLI::App& app) {
  auto a = std::make_shared<AlignArgs>();
  CLI::App* c = app.add_subcommand(
      "align", "Estimate the camera clock offset from the frames and the rotations");
  c->add_option("--cam", a->cam, "camera file camN.mat")->required();
  a->source.addOptions(*c);
  c->add_option("--search", a->search_s, "search offsets in [-S, +S] seconds")
      ->check(CLI::Range(0.1, 10.0));
  c->add_flag("--json", a->json, "machine-readable output");
  a->camera.addOptions(*c);
  return [a] { return runAlign(*a); };
}

}  // namespace ukfpano::app
