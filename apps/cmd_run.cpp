#include <cstdio>

#include "alignment.hpp"
#include "commands.hpp"
#include "exposure.hpp"
#include "frame_digest_pass.hpp"
#include "imu_orientation.hpp"
#include "inputs.hpp"
#include "lens_calibration.hpp"
#include "refinement.hpp"
#include "render_setup.hpp"
#include "rpy_plot.hpp"
#include "streamed_render.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/imu_formats.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/lens_file.hpp"
#include "ukfpano/media/panorama_file.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/stitch.hpp"
#include "video_render.hpp"

namespace ukfpano::app {
namespace {

struct RunArgs {
  std::string imu, cam, vicon, out, plot;
  std::string time_offset = "auto";
  std::string refine = "on", parallax = "keep", report;
  std::string imu_to_cam = "auto";
  std::string smooth = "on";
  std::string calibrate_lens, lens_out;
  int width = 2048;
  std::string blend = "feather";
  std::string exposure = "auto";
  CameraOptions camera;
  BackendOptions backend;
  VideoOptions video;
};

int runRun(const RunArgs& a) {
  const render::PanoramaSpec pano{a.width, a.width / 2};
  if (const auto problem = blendProblem(a.blend, pano, false, !a.video.path.empty())) {
    std::fprintf(stderr, "ukfpano: error: %s\n", problem->c_str());
    return kExitUsage;
  }
  media::PanoramaFile out(a.out, pano);
  struct Stage {
    const char* name;
    double s;
  };
  std::vector<Stage> stages;
  Stopwatch t;
  PreparedImu imu = io::loadPreparedImu(a.imu, Calibration::shipped());
  std::vector<FaultInterval> faults = imu.faults;
  RotationLog vicon;
  if (!a.vicon.empty()) vicon = io::loadViconChecked(a.vicon, faults);
  std::unique_ptr<media::FrameReader> reader = media::openFrames(a.cam);
  const int width = reader->width(), height = reader->height();
  const std::optional<align::LensFamily> calibrate =
      lensToCalibrate(a.calibrate_lens, a.camera, width, height);
  if (!calibrate && !a.lens_out.empty())
    throw io::InputError(a.lens_out,
                         "--lens-out writes a self-calibrated lens, but the lens is given (--lens "
                         "or --fx --fy --cx --cy): nothing to calibrate");
  if (calibrate && a.refine == "off")
    throw io::InputError(a.cam, "no lens for " + std::to_string(width) + " x " +
                                    std::to_string(height) +
                                    " frames and --refine off, which self-calibrates it: give "
                                    "--lens FILE or --fx --fy --cx --cy");
  if (calibrate && a.calibrate_lens.empty())
    std::fprintf(stderr,
                 "camera: no lens given for %d x %d frames: self-calibrating a fisheye with the "
                 "registration (give --lens FILE or --fx --fy --cx --cy to skip)\n",
                 width, height);
  // While calibrating, the starting model; the calibrated lens replaces it after refine.
  render::CameraModel camera = calibrate
                                   ? calibrationStart(a.camera, width, height, a.cam, *calibrate)
                                   : a.camera.model(width, height, a.cam);
  align::RegistrationOptions options;
  options.calibrate = calibrate;
  // First pass: the frames' digest, all that the estimates read (frame_digest_pass.hpp); with
  // nothing to estimate from the frames the render pass is the only one.
  const DigestNeeds needs{.time_offset = a.time_offset == "auto",
                          .imu_to_cam = a.imu_to_cam == "auto",
                          .registration = a.refine == "on"
                                              ? std::optional(align::featureSettings(options))
                                              : std::nullopt,
                          .photometric = compensatesExposure(a.exposure) && a.video.path.empty()};
  align::FrameDigest frames =
      needs.time_offset || needs.imu_to_cam || needs.registration || needs.photometric
          ? digestCameraFrames(std::move(reader), a.cam, needs)
          : align::FrameDigest{};
  stages.push_back({"digest", t.seconds()});

  // Into the camera frame before anything filters it: every later stage assumes that frame.
  t.restart();
  std::string imu_to_cam_how;
  std::optional<double> gyro_offset_s;
  const Mat3 R_cam_imu =
      orientImu(imu, a.imu_to_cam, &frames, &camera, &imu_to_cam_how, &gyro_offset_s);
  stages.push_back({"imu-to-cam", t.seconds()});

  t.restart();
  const FilterResult filtered =
      runFilter(imu, FilterParams{}, FilterMode::kUkf, smoothingOption(a.smooth));
  const RotationLog ukf = filtered.asRotationLog();
  stages.push_back({"filter", t.seconds()});

  t.restart();
  const double offset = a.time_offset == "auto"
                            ? autoTimeOffset(frames, camera, ukf, 1.0, gyro_offset_s)
                            : std::stod(a.time_offset);
  frames.releaseLevels();
  stages.push_back({"align", t.seconds()});

  std::optional<align::Registration> registration;
  if (a.refine == "on") {
    t.restart();
    try {
      registration = refineWithProgress(frames, camera, ukf, offset, imu.faults, options);
    } catch (const AlignmentRefused& e) {
      if (!calibrate) throw;
      throw AlignmentRefused(std::string(e.what()) +
                             "; give the lens: --lens FILE or --fx --fy --cx --cy");
    }
    if (registration->report.lens) {
      camera = align::lensCameraModel(*registration->report.lens);
      if (!a.lens_out.empty()) media::writeLensFile(a.lens_out, camera);
    }
    stages.push_back({"refine", t.seconds()});
  }
  const RotationLog& rotations = registration ? registration->rotations : ukf;
  // `--parallax drop`: the frames of the rotation-inconsistent spans stay out of the panorama.
  const bool drop =
      registration && a.parallax == "drop" && !registration->report.inconsistent_spans.empty();
  const auto kept = [&](std::size_t k) {
    return !drop || !align::inInconsistentSpan(registration->report, k);
  };
  const auto noFrame = [&] {
    return io::InputError(
        a.cam, "no frame falls within the IMU recording (offset " + std::to_string(offset) + " s)");
  };
  if (frames.count() > 0) {  // else the render pass finds out
    std::vector<double> kept_ts;
    for (std::size_t k = 0; k < frames.count(); ++k)
      if (kept(k)) kept_ts.push_back(frames.ts[k]);
    if (render::matchFrames(kept_ts, rotations, offset).frame_index.empty()) throw noFrame();
  }
  ExposureResult exposure;
  if (compensatesExposure(a.exposure) && !a.video.path.empty())
    exposure.failure = kVideoUncompensated;
  if (needs.photometric && frames.count() > 0) {
    t.restart();
    exposure = estimateExposure(a.exposure, frames, rotations, offset, camera);
    stages.push_back({"exposure", t.seconds()});
  }

  // Second pass: the panorama streams; the seam check reads the same batches. The digest's
  // features are no longer needed: only the frame times stay.
  const std::vector<double> frame_ts = std::move(frames.ts);
  frames = align::FrameDigest{};
  releaseFreedMemory();
  t.restart();
  SeamCheck seams;
  double covered = 0;
  std::size_t frames_rendered = 0;
  render::StreamedStitch streamed;
  std::optional<align::FrameAgreementStream> seam_stream;
  if (registration) seam_stream.emplace(seamStream(frame_ts, camera, ukf, *registration, offset));
  const BatchTap tap = [&](const FrameStack& batch) {
    if (seam_stream) seam_stream->add(batch);
  };
  const render::StitchOptions stitch{.pano = pano,
                                     .blend = *render::parseBlend(a.blend),
                                     .time_offset_s = offset,
                                     .photometric = exposure.model()};
  if (a.video.path.empty()) {
    streamed = streamPanorama(a.cam, camera, rotations, a.backend,
                              {.stitch = stitch, .sharpen = render::kDefaultSharpen}, out, {}, tap,
                              drop ? FrameFilter(kept) : FrameFilter{}, std::move(reader));
    if (streamed.used == 0) throw noFrame();  // nothing written
    out.commit();
    covered = streamed.covered;
    frames_rendered = streamed.frames_read;
  } else {
    // The growing video streams the input too, one batch of frames at a time.
    if (!reader) reader = media::openFrames(a.cam);
    const std::size_t declared = reader->declaredCount();
    const FrameFilter keep = drop ? FrameFilter(kept) : FrameFilter{};
    const std::unique_ptr<render::Renderer> renderer = openRenderer(a.backend);
    const StreamResult r =
        renderVideo(*renderer, inputBatches(std::move(reader), &tap, keep), declared, camera,
                    rotations, stitch, render::kDefaultSharpen, a.out, a.video);
    if (r.used == 0) throw noFrame();  // nothing written
    covered = r.covered;
    streamed.used = r.used;
    streamed.outside_range = r.outside_range;
    streamed.in_gap = r.in_gap;
    frames_rendered = r.frames_read;
  }
  if (seam_stream) seams = seamsOf(*seam_stream);
  if (registration)
    writeReport(a.report, *registration, offset, seams, exposureJson(exposure, camera));
  stages.push_back({"render", t.seconds()});

  std::optional<Metrics> metrics;
  if (!a.vicon.empty()) {
    t.restart();
    const double lag = estimateViconLag(imu.samples, vicon, 1.0);
    metrics = evaluate(ukf, vicon, {.vicon_lag_s = lag});
    const std::string plot =
        a.plot.empty() ? (std::filesystem::path(a.out).replace_extension("").string() + "_rpy.png")
                       : a.plot;
    const RotationLog predicted =
        runFilter(imu, FilterParams{}, FilterMode::kPredict).asRotationLog();
    writeRpyPlot(plot, std::filesystem::path(a.imu).filename().string(),
                 {{"Vicon", &vicon, -lag, 0.0},
                  {"gyro only", &predicted, 0.0, headingRad(metrics)},
                  {"UKF", &ukf, 0.0, headingRad(metrics)}},
                 imu.samples.front().t);
    std::printf("wrote %s\n", plot.c_str());
    stages.push_back({"evaluate", t.seconds()});
  }

  std::printf("wrote %s: %d x %d, %.1f %% covered%s%s\n", a.out.c_str(), pano.width, pano.height,
              100.0 * covered, a.video.path.empty() ? "" : ", video ", a.video.path.c_str());
  std::printf("frames: %zu of %zu used (%zu outside the IMU recording, %zu in gaps)\n",
              streamed.used, frames_rendered, streamed.outside_range, streamed.in_gap);
  std::printf("imu-to-cam: %s (%s)\n", describeImuToCam(R_cam_imu).c_str(), imu_to_cam_how.c_str());
  std::printf("time offset: %+.4f s (%s)\n", offset,
              a.time_offset == "auto" ? "estimated" : "given");
  if (registration) {
    printRegistration(stdout, *registration);
    if (registration->report.lens && !a.lens_out.empty())
      std::printf("wrote %s (the self-calibrated lens, for --lens)\n", a.lens_out.c_str());
    printSeams(stdout, seams);
    if (!registration->report.inconsistent_spans.empty())
      std::printf("refine: frames in those spans were %s the panorama (--parallax %s)\n",
                  a.parallax == "drop" ? "left out of" : "kept in", a.parallax.c_str());
  } else {
    std::printf("refine: off (UKF rotations as they are)\n");
  }
  printExposure(stdout, exposure, camera);
  std::printf("faults: %zu", faults.size());
  for (const FaultInterval& f : faults)
    std::printf("%s%s %s %s %.2f s", &f == &faults.front() ? " (" : ", ", f.source.c_str(),
                f.channel.c_str(), f.kind.c_str(), f.t_end - f.t_start);
  std::printf("%s\n", faults.empty() ? "" : ")");
  if (metrics)
    std::printf("UKF accuracy vs Vicon: geodesic mean %.2f deg, roll/pitch RMS %.2f/%.2f deg\n",
                metrics->geodesic_mean_deg, metrics->roll_rms_deg, metrics->pitch_rms_deg);
  std::printf("stages:");
  for (const Stage& s : stages) std::printf(" %s %.2f s", s.name, s.s);
  std::printf("\n");
  return kExitOk;
}

}  // namespace

Action addRunCommand(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* c = app.add_subcommand(
      "run",
      "IMU + camera file -> panorama: calibrate, filter, align the clocks, refine from the "
      "frames, render");
  c->add_option("--imu", a->imu, kImuFormatsHelp)->required();
  c->add_option("--cam", a->cam,
                "camera frames: camN.mat, a video file, or an image folder with times.csv")
      ->required();
  c->add_option("--out", a->out, "panorama (.jpg carries Photo Sphere metadata, .png, .tif)")
      ->required();
  c->add_option("--vicon", a->vicon, "Vicon file: adds accuracy and the RPY plot");
  c->add_option("--plot", a->plot, "RPY plot path (default: OUT_rpy.png, with --vicon)");
  c->add_option("--video", a->video.path, "also write the panorama as it grows (.mp4, .avi)");
  c->add_option("--fps", a->video.fps, "video frame rate")->check(CLI::Range(1.0, 240.0));
  c->add_option("--time-offset", a->time_offset, "camera clock offset in seconds, or auto")
      ->check(timeOffsetValidator);
  c->add_option("--refine", a->refine,
                "refine the UKF's per-frame rotations from the frames: on (default) or off")
      ->check(CLI::IsMember({"on", "off"}));
  c->add_option("--parallax", a->parallax,
                "frames in spans whose matches fit no rotation (parallax, moving scene): keep "
                "(default) or drop from the panorama")
      ->check(CLI::IsMember({"keep", "drop"}));
  c->add_option("--report", a->report, "registration report (JSON)");
  addImuToCamOption(*c, a->imu_to_cam);
  addSmoothOption(*c, a->smooth);
  c->add_option("--width", a->width, "panorama width (height = width / 2)")
      ->check(CLI::Range(16, 16384));
  addBlendOption(*c, a->blend);
  addExposureOption(*c, a->exposure);
  a->camera.addOptions(*c);
  addLensCalibrationOptions(*c, a->calibrate_lens, a->lens_out, false);
  a->backend.addOptions(*c);
  return [a] { return runRun(*a); };
}

}  // namespace ukfpano::app
