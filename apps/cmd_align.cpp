#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "alignment.hpp"
#include "commands.hpp"
#include "frame_digest_pass.hpp"
#include "inputs.hpp"
#include "render_setup.hpp"
#include "ukfpano/core/stopwatch.hpp"

namespace ukfpano::app {

namespace {

/// With the gyro-against-images offset known, the frame-based search covers this much either
/// side of it (that offset is good to a few milliseconds; 0.3 s keeps room for the uniqueness
/// check, which compares minima more than 0.1 s apart).
constexpr double kSearchAroundGyroOffsetS = 0.3;

}  // namespace

double autoTimeOffset(const align::FrameDigest& frames, const render::CameraModel& camera,
                      const RotationLog& log, double search_s,
                      std::optional<double> gyro_offset_s) {
  const Stopwatch elapsed;
  const auto r = align::estimateTimeOffset(
      frames, camera, log,
      {.search_s = gyro_offset_s ? std::min(search_s, kSearchAroundGyroOffsetS) : search_s,
       .centre_s = gyro_offset_s.value_or(0.0),
       .centre_is_estimate = gyro_offset_s.has_value()});
  if (!r && gyro_offset_s) {
    std::fprintf(stderr,
                 "time offset: the frame-based estimate refused (%s, %.1f s); using the "
                 "gyro-against-images offset %+.4f s\n",
                 r.reason().c_str(), elapsed.seconds(), *gyro_offset_s);
    return *gyro_offset_s;
  }
  if (!r) throw AlignmentRefused("cannot estimate the camera time offset: " + r.reason());
  std::fprintf(stderr,
               "time offset: %+.4f s +- %.1f ms (confidence %.2f, %zu frame pairs, %.1f s)\n",
               r->offset_s, 1e3 * r->uncertainty_s, r->confidence, r->pairs, elapsed.seconds());
  return r->offset_s;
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
  const bool imu_to_cam = !a.source.imu.empty() && a.source.imu_to_cam == "auto";
  std::unique_ptr<media::FrameReader> reader = media::openFrames(a.cam);
  const render::CameraModel camera = a.camera.model(reader->width(), reader->height(), a.cam);
  const align::FrameDigest frames =
      digestCameraFrames(std::move(reader), a.cam, {.time_offset = true, .imu_to_cam = imu_to_cam});
  const RotationLog log = a.source.load(nullptr, &frames, &camera);
  const Stopwatch elapsed;
  const auto r = align::estimateTimeOffset(frames, camera, log, {.search_s = a.search_s});
  const double seconds = elapsed.seconds();
  if (a.json) {
    nlohmann::json j = {{"ok", r.ok()}, {"time_s", seconds}};
    if (r) {
      j.update({{"offset_s", r->offset_s},
                {"uncertainty_s", r->uncertainty_s},
                {"confidence", r->confidence},
                {"pairs", r->pairs},
                {"evaluations", r->evaluations}});
    } else {
      j["reason"] = r.reason();
    }
    std::printf("%s\n", j.dump(2).c_str());
  }
  if (!r) {
    std::fprintf(stderr, "ukfpano: error: cannot estimate the camera time offset: %s\n",
                 r.reason().c_str());
    return kExitNumerical;
  }
  if (!a.json)
    std::printf(
        "offset %+.4f s +- %.1f ms (confidence %.2f; %zu frame pairs, %zu evaluations, "
        "%.1f s): frame ts was captured at ts - offset\n",
        r->offset_s, 1e3 * r->uncertainty_s, r->confidence, r->pairs, r->evaluations, seconds);
  return kExitOk;
}

}  // namespace

Action addAlignCommand(CLI::App& app) {
  auto a = std::make_shared<AlignArgs>();
  CLI::App* c = app.add_subcommand(
      "align", "Estimate the camera clock offset from the frames and the rotations");
  c->add_option("--cam", a->cam,
                "camera frames: camN.mat, a video file, or an image folder with times.csv")
      ->required();
  a->source.addOptions(*c);
  c->add_option("--search", a->search_s, "search offsets in [-S, +S] seconds")
      ->check(CLI::Range(0.1, 10.0));
  c->add_flag("--json", a->json, "machine-readable output");
  a->camera.addOptions(*c);
  return [a] { return runAlign(*a); };
}

}  // namespace ukfpano::app
