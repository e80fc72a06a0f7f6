#include <cmath>
#include <cstdio>

#include "alignment.hpp"
#include "commands.hpp"
#include "exposure.hpp"
#include "frame_digest_pass.hpp"
#include "inputs.hpp"
#include "render_setup.hpp"
#include "streamed_render.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/media/gains_file.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/media/panorama_file.hpp"
#include "ukfpano/render/photometric.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/stitch.hpp"
#include "ukfpano/sim/synth.hpp"
#include "video_render.hpp"

namespace ukfpano::app {
namespace {

/// Widest panorama the CLI writes (band by band beyond 16384 x 8192).
constexpr int kMaxCliWidth = 65536;

struct RenderArgs {
  std::string cam, out;
  RotationSource source;
  CameraOptions camera;
  BackendOptions backend;
  int width = 2048;
  std::optional<int> height;
  std::string projection = "equirect", blend = "feather";
  double lat_max_deg = 75.0;
  std::string time_offset = "0";
  double max_gap_s = 0.1;
  float sharpen = render::kDefaultSharpen;
  render::BandOptions bands;
  VideoOptions video;
  bool gather = false;
  std::string exposure = "auto";
};

render::PanoramaSpec panoramaSpec(const RenderArgs& a) {
  render::PanoramaSpec p;
  p.projection = *render::parseProjection(a.projection);
  p.lat_max_rad = float(a.lat_max_deg * M_PI / 180.0);
  p.width = a.width;
  p.height = a.height.value_or(render::naturalHeight(p.projection, a.width, p.lat_max_rad));
  if (p.height < 8 || p.height > kMaxCliWidth)  // a natural height of extreme --lat-max
    throw CLI::ValidationError("--height", "must be in [8, " + std::to_string(kMaxCliWidth) +
                                               "], got " + std::to_string(p.height));
  if (p.projection == render::Projection::kCylindrical)
    std::fprintf(stderr,
                 "cylindrical: latitude clamped to +-%.1f deg (tan(latitude) is singular at the "
                 "poles; --lat-max)\n",
                 a.lat_max_deg);
  return p;
}

bool imuToCamFromFrames(const RenderArgs& a) {
  return !a.source.imu.empty() && a.source.imu_to_cam == "auto";
}

/// Exposure compensation needs the frames' photometric grids before the render pass. The
/// growing video is not compensated (render::Panorama adds frames as they are).
bool estimatesExposure(const RenderArgs& a) {
  return compensatesExposure(a.exposure) && a.video.path.empty();
}

/// True when only the render pass needs the frames' pixels: no clock offset, IMU-to-camera
/// rotation or exposure to estimate from them, no growing video. Such renders stream
/// (streamed_render.hpp) from the input opened once for the camera model.
bool streams(const RenderArgs& a) {
  return !a.gather && a.time_offset != "auto" && a.video.path.empty() && !imuToCamFromFrames(a) &&
         !estimatesExposure(a);
}

/// What the estimates read from the frames (frame_digest_pass.hpp).
DigestNeeds digestNeeds(const RenderArgs& a) {
  return {.time_offset = a.time_offset == "auto",
          .imu_to_cam = imuToCamFromFrames(a),
          .photometric = estimatesExposure(a)};
}

void printVideo(const RenderArgs& a, const StreamResult& r) {
  std::printf(
      "wrote %s (%d video frames) and %s: %zu frames streamed at %.0f frames/s, %.1f %% "
      "covered\n",
      a.video.path.c_str(), r.video_frames, a.out.c_str(), r.used,
      double(r.used) / std::max(r.add_frames_s, 1e-9), 100.0 * r.covered);
}

int runRender(const RenderArgs& a) {
  const render::PanoramaSpec pano = panoramaSpec(a);
  if (const auto problem = blendProblem(a.blend, pano, a.bands.force, !a.video.path.empty())) {
    std::fprintf(stderr, "ukfpano: error: %s\n", problem->c_str());
    return kExitUsage;
  }
  if (compensatesExposure(a.exposure) && !a.video.path.empty())
    std::fprintf(stderr, "exposure: off (%s)\n", kVideoUncompensated);
  media::PanoramaFile out(a.out, pano);
  ExposureResult exposure;
  const auto streamOptions = [&](double time_offset_s) {
    return render::StreamOptions{.stitch = {.pano = pano,
                                            .blend = *render::parseBlend(a.blend),
                                            .time_offset_s = time_offset_s,
                                            .max_gap_s = a.max_gap_s,
                                            .photometric = exposure.model()},
                                 .sharpen = a.sharpen};
  };
  if (streams(a))
    return renderStreamed(a.cam, a.out, out, a.camera, a.source, a.backend,
                          streamOptions(std::stod(a.time_offset)), a.bands);
  if (!a.gather) {
    // The estimates read the frames' digest (first pass, when there are any); the panorama or
    // its growing video streams (second pass).
    std::unique_ptr<media::FrameReader> reader = media::openFrames(a.cam);
    const render::CameraModel camera = a.camera.model(reader->width(), reader->height(), a.cam);
    const DigestNeeds needs = digestNeeds(a);
    align::FrameDigest digest;
    if (needs.time_offset || needs.imu_to_cam || needs.photometric)
      digest = digestCameraFrames(std::move(reader), a.cam, needs);
    std::optional<double> gyro_offset_s;
    const RotationLog log = a.source.load(nullptr, &digest, &camera, &gyro_offset_s);
    const double time_offset_s = a.time_offset == "auto"
                                     ? autoTimeOffset(digest, camera, log, 1.0, gyro_offset_s)
                                     : std::stod(a.time_offset);
    if (needs.photometric)
      exposure = estimateExposure(a.exposure, digest, log, time_offset_s, camera);
    digest = align::FrameDigest{};
    releaseFreedMemory();
    if (a.video.path.empty())
      return renderStreamed(a.cam, a.out, out, camera, log, a.backend, streamOptions(time_offset_s),
                            a.bands, std::move(reader));
    if (!reader) reader = media::openFrames(a.cam);
    const std::size_t declared = reader->declaredCount();
    const std::unique_ptr<render::Renderer> renderer = openRenderer(a.backend);
    const StreamResult r =
        renderVideo(*renderer, inputBatches(std::move(reader), nullptr, {}), declared, camera, log,
                    streamOptions(time_offset_s).stitch, a.sharpen, a.out, a.video);
    if (r.used == 0)
      throw io::InputError(a.cam,
                           "no frame has a rotation: the frame times minus the time offset (" +
                               std::to_string(time_offset_s) + " s) miss the rotation log");
    printVideo(a, r);
    return kExitOk;
  }
  FrameStack frames = loadCameraFrames(a.cam);
  const render::CameraModel camera = a.camera.model(frames.width, frames.height, a.cam);
  std::optional<double> gyro_offset_s;
  const align::FrameDigest digest = align::digestFrames(frames, digestOptions(digestNeeds(a)));
  const RotationLog log = a.source.load(nullptr, &digest, &camera, &gyro_offset_s);
  const double time_offset_s = a.time_offset == "auto"
                                   ? autoTimeOffset(digest, camera, log, 1.0, gyro_offset_s)
                                   : std::stod(a.time_offset);
  if (estimatesExposure(a))
    exposure = estimateExposure(a.exposure, digest, log, time_offset_s, camera);
  const render::StitchPlan plan = render::planStitch(frames, camera, log,
                                                     {.pano = pano,
                                                      .blend = *render::parseBlend(a.blend),
                                                      .time_offset_s = time_offset_s,
                                                      .max_gap_s = a.max_gap_s,
                                                      .photometric = exposure.model()});
  const render::MatchedFrames& m = plan.matched;
  std::fprintf(stderr, "frames: %zu in %s, %zu with a rotation", frames.count(), a.cam.c_str(),
               m.frame_index.size());
  if (m.skipped())
    std::fprintf(stderr,
                 "; skipped %zu outside the rotation time range [%.3f, %.3f] s and %zu "
                 "in tracking gaps (time offset %+.3f s)",
                 m.outside_range, log.t.front(), log.t.back(), m.in_gap, time_offset_s);
  std::fprintf(stderr, "\n");
  if (m.frame_index.empty())
    throw io::InputError(a.cam, "no frame has a rotation: frame times [" +
                                    std::to_string(frames.ts.front()) + ", " +
                                    std::to_string(frames.ts.back()) +
                                    "] s minus the time offset miss the rotation log");
  const Stopwatch sharpen_time;
  render::sharpenFrames(frames, a.sharpen);
  const double sharpen_s = sharpen_time.seconds();

  ProgressLine progress;
  const std::unique_ptr<render::Renderer> renderer = openRenderer(a.backend, &progress);
  const render::CompositeJob& job = plan.job;
  if (!a.video.path.empty()) {
    printVideo(a, renderVideo(*renderer, job, a.out, a.video));
    return kExitOk;
  }
  render::RenderStats stats;
  const Stopwatch render_time;
  const double covered = stitchToFile(*renderer, job, out, a.bands, progress, &stats);
  const double render_s = render_time.seconds();
  std::printf(
      "wrote %s: %d x %d %s, %s blend, %zu frames, %.1f %% covered; prefilter %.2f s, "
      "render and write %.2f s (%.0f M pixel-frame samples/s rendering)\n",
      a.out.c_str(), pano.width, pano.height, render::toString(pano.projection), a.blend.c_str(),
      m.frame_index.size(), 100.0 * covered, sharpen_s, render_s,
      double(stats.samples) / stats.total_s() / 1e6);
  return kExitOk;
}

struct SynthArgs {
  std::string world, out;
  RotationSource source;
  CameraOptions camera;
  BackendOptions backend;
  double rate_hz = 10.0;
  double offset_s = 0.0;
  int supersample = 4;
  double max_gap_s = 0.1;
  std::string gains;                       ///< gains file (docs/conventions.md#gains-file)
  std::optional<double> log_normal_sigma;  ///< or log-normal gains of this sigma
  std::uint32_t seed = 1;
  std::string vignetting;  ///< "a,b,c"
};

/// "a,b,c" -> the polynomial; a usage error (exit 1) for anything else.
render::Vignetting parseVignetting(const std::string& text) {
  render::Vignetting v;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%f,%f,%f%c", &v.a, &v.b, &v.c, &extra) != 3)
    throw CLI::ValidationError("--vignetting", "expects a,b,c (three numbers), got '" + text + "'");
  return v;
}

/// The exposure and fall-off synth applies; checked before any frame is made, so bad input
/// leaves no output.
render::PhotometricModel synthPhotometric(const SynthArgs& a, const render::CameraModel& camera,
                                          std::size_t frames) {
  render::PhotometricModel m;
  if (!a.vignetting.empty()) {
    m.vignetting = parseVignetting(a.vignetting);
    if (const auto problem = render::vignettingProblem(camera, m.vignetting))
      throw io::InputError("--vignetting " + a.vignetting, *problem);
  }
  if (!a.gains.empty()) m.gains = media::readGainsFile(a.gains, frames);
  if (a.log_normal_sigma) m.gains = sim::logNormalGains(frames, *a.log_normal_sigma, a.seed);
  return m;
}

int runSynth(const SynthArgs& a) {
  const Rgba8Image world = media::readImage(a.world);
  if (world.width != 2 * world.height)
    throw io::InputError(a.world, "an equirectangular world must be 2:1, found " +
                                      std::to_string(world.width) + " x " +
                                      std::to_string(world.height));
  if (world.width > render::kMaxPanoramaSide)
    throw io::InputError(a.world,
                         "wider than " + std::to_string(render::kMaxPanoramaSide) + " pixels");
  const RotationLog log = a.source.load();
  sim::SynthJob job;
  job.camera = a.camera.synthModel(a.world);
  job.world = &world;
  job.supersample = a.supersample;
  const std::size_t gaps = sim::addFramesAlong(job, log, a.rate_hz, a.offset_s, a.max_gap_s);
  if (job.ts.empty()) throw io::InputError(a.out, "no frame time has a rotation");
  std::fprintf(stderr,
               "synth: %zu frames at %.2f Hz (%zu skipped in tracking gaps), offset %+.3f s\n",
               job.ts.size(), a.rate_hz, gaps, a.offset_s);
  const render::PhotometricModel photometric = synthPhotometric(a, job.camera, job.ts.size());
  FrameStack frames;
  if (a.backend.cpu) {
    frames = sim::synthesizeCpu(job);
  } else {
    render::VulkanContext ctx({a.backend.device, a.backend.validation});
    std::fprintf(stderr, "synth: Vulkan on %s\n", ctx.deviceName().c_str());
    sim::GpuSynthesizer gpu(ctx);
    frames = gpu.render(job);
  }
  if (!photometric.isIdentity()) {
    sim::applyPhotometric(frames, job.camera, photometric);
    std::fprintf(stderr, "synth: %s gains, vignetting 1 + %g r^2 + %g r^4 + %g r^6\n",
                 photometric.gains.empty() ? "no"
                 : a.gains.empty()         ? "log-normal"
                                           : "file",
                 double(photometric.vignetting.a), double(photometric.vignetting.b),
                 double(photometric.vignetting.c));
  }
  io::writeCameraFile(a.out, frames);
  std::printf("wrote %s: %zu frames of %d x %d\n", a.out.c_str(), frames.count(), frames.width,
              frames.height);
  return kExitOk;
}

}  // namespace

Action addRenderCommand(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* c = app.add_subcommand("render", "Stitch camera frames into a panorama (Vulkan)");
  c->add_option("--cam", a->cam,
                "camera frames: camN.mat, a video file, or an image folder with times.csv")
      ->required();
  a->source.addOptions(*c);
  c->add_option("--out", a->out, "panorama image (.png and .tif keep an alpha mask, .jpg)")
      ->required();
  c->add_option("--width", a->width, "panorama width in pixels")
      ->check(CLI::Range(16, kMaxCliWidth));
  c->add_option("--height", a->height, "panorama height (default: W/2, or square pixels)")
      ->check(CLI::Range(8, kMaxCliWidth));
  c->add_option("--projection", a->projection, "equirect (default) or cylindrical")
      ->check(CLI::IsMember({"equirect", "cylindrical"}));
  c->add_option("--lat-max", a->lat_max_deg, "cylindrical: latitude clamp in degrees")
      ->check(CLI::Range(1.0, 89.0));
  addBlendOption(*c, a->blend);
  c->add_option("--time-offset", a->time_offset,
                "camera clock offset in seconds (frame ts was captured at ts - offset), or "
                "auto to estimate it from the frames")
      ->check(timeOffsetValidator);
  c->add_option("--sharpen", a->sharpen,
                "interpolation prefilter amount a of [-a, 1+2a, -a] (0: off)")
      ->check(CLI::Range(0.0f, 0.45f));
  c->add_option("--band-rows", a->bands.rows,
                "rows per band beyond 16384 x 8192 (bands are streamed to the file)")
      ->check(CLI::Range(1, 8192));
  c->add_option("--region-width", a->bands.region_width, "widest region rendered at once")
      ->check(CLI::Range(16, render::kMaxPanoramaSide));
  c->add_flag("--banded", a->bands.force, "write band by band even when the panorama fits");
  addExposureOption(*c, a->exposure);
  c->add_flag("--gather", a->gather,
              "load every frame before rendering instead of streaming them (the same image; "
              "for comparison)");
  c->add_option(
      "--video", a->video.path,
      "also write the panorama as it grows, one video frame per camera frame (.mp4, .avi)");
  c->add_option("--fps", a->video.fps, "video frame rate")->check(CLI::Range(1.0, 240.0));
  c->add_option("--video-every", a->video.every, "one video frame per N camera frames")
      ->check(CLI::Range(1, 100000));
  c->add_option("--video-width", a->video.max_width, "largest video width (scaled down)")
      ->check(CLI::Range(16, 16384));
  a->camera.addOptions(*c);
  a->backend.addOptions(*c);
  return [a] { return runRender(*a); };
}

Action addSynthCommand(CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  CLI::App* c = app.add_subcommand(
      "synth", "Render camera frames from an equirectangular world image (camN.mat format)");
  c->add_option("--world", a->world, "equirectangular image (2:1)")->required();
  a->source.addOptions(*c);
  c->add_option("--rate", a->rate_hz, "frames per second")->check(CLI::Range(0.01, 1000.0));
  c->add_option("--offset", a->offset_s, "stamp frames ts = t_capture + offset (seconds)")
      ->check(CLI::Range(-3600.0, 3600.0));
  c->add_option("--supersample", a->supersample, "rays per pixel side")->check(CLI::Range(1, 8));
  c->add_option("--out", a->out, "camera file to write (.mat)")->required();
  CLI::Option* gains = c->add_option(
      "--gains", a->gains,
      "multiply frame k by the gain on line k of this text file (1 number, or 3 for r g b)");
  c->add_option("--log-normal-gains", a->log_normal_sigma,
                "multiply each frame by a log-normal gain exp(sigma N(0,1)) (--seed)")
      ->check(CLI::Range(0.0, 2.0))
      ->excludes(gains);
  c->add_option("--seed", a->seed, "seed of --log-normal-gains");
  c->add_option("--vignetting", a->vignetting,
                "a,b,c: multiply by the fall-off 1 + a r^2 + b r^4 + c r^6, r = 1 at the frame's "
                "half-diagonal from the principal point");
  a->camera.addOptions(*c);
  a->backend.addOptions(*c);
  return [a] { return runSynth(*a); };
}

Action addDevicesCommand(CLI::App& app) {
  app.add_subcommand("devices", "List the Vulkan devices (indices for --device)");
  return [] {
    const auto devices = render::VulkanContext::listDevices();
    if (devices.empty()) std::printf("no Vulkan devices\n");
    for (std::size_t i = 0; i < devices.size(); ++i)
      std::printf("%zu: %s\n", i, devices[i].c_str());
    return kExitOk;
  };
}

}  // namespace ukfpano::app
