// `ukfpano refine`: per-frame rotations refined from the frames, the rotations as the prior.
#include <cstdio>

#include "alignment.hpp"
#include "commands.hpp"
#include "frame_digest_pass.hpp"
#include "inputs.hpp"
#include "lens_calibration.hpp"
#include "refinement.hpp"
#include "render_setup.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/media/lens_file.hpp"

namespace ukfpano::app {
namespace {

struct RefineArgs {
  std::string cam, out, report;
  RotationSource source;
  CameraOptions camera;
  std::string time_offset = "auto";
  std::string features = "orb";
  std::string calibrate_lens, lens_out;
  unsigned threads = 0;
};

int runRefine(const RefineArgs& a) {
  std::unique_ptr<media::FrameReader> reader = media::openFrames(a.cam);
  const int width = reader->width(), height = reader->height();
  const render::CameraModel camera =
      a.calibrate_lens.empty() ? a.camera.model(width, height, a.cam)
                               : calibrationStart(a.camera, width, height, a.cam,
                                                  *align::parseLensFamily(a.calibrate_lens));
  align::RegistrationOptions o;
  o.features = *align::parseFeatureKind(a.features);
  o.threads = a.threads;
  if (!a.calibrate_lens.empty()) o.calibrate = align::parseLensFamily(a.calibrate_lens);
  // The frames pass once through a digest (what the estimates read); the seam check streams
  // them again.
  align::FrameDigest frames =
      digestCameraFrames(std::move(reader), a.cam,
                         {.time_offset = a.time_offset == "auto",
                          .imu_to_cam = !a.source.imu.empty() && a.source.imu_to_cam == "auto",
                          .registration = align::featureSettings(o),
                          .threads = a.threads});
  std::vector<FaultInterval> faults;
  std::optional<double> gyro_offset_s;
  const RotationLog prior = a.source.load(&faults, &frames, &camera, &gyro_offset_s);
  const double offset = a.time_offset == "auto"
                            ? autoTimeOffset(frames, camera, prior, 1.0, gyro_offset_s)
                            : std::stod(a.time_offset);
  frames.releaseLevels();
  const align::Registration r = refineWithProgress(frames, camera, prior, offset, faults, o);
  // The seam check streams the frames again: of the digest only the times stay.
  const std::vector<double> frame_ts = std::move(frames.ts);
  frames = align::FrameDigest{};
  releaseFreedMemory();
  io::writeRotationCsv(a.out, r.rotations);
  if (!a.lens_out.empty()) media::writeLensFile(a.lens_out, align::lensCameraModel(*r.report.lens));
  // Both seam figures through the lens the frames were registered with.
  const SeamCheck seams =
      checkSeams(a.cam, frame_ts, r.report.lens ? align::lensCameraModel(*r.report.lens) : camera,
                 prior, r, offset);
  writeReport(a.report, r, offset, seams);
  printRegistration(stdout, r);
  printSeams(stdout, seams);
  std::printf("wrote %s (%zu rotations)%s%s%s%s\n", a.out.c_str(), r.rotations.size(),
              a.lens_out.empty() ? "" : ", ", a.lens_out.c_str(), a.report.empty() ? "" : " and ",
              a.report.c_str());
  return kExitOk;
}

}  // namespace

Action addRefineCommand(CLI::App& app) {
  auto a = std::make_shared<RefineArgs>();
  CLI::App* c = app.add_subcommand(
      "refine",
      "Refine the per-frame rotations from the frames (image registration, the rotations as "
      "the prior); writes a rotation CSV for render, evaluate and align");
  c->add_option("--cam", a->cam,
                "camera frames: camN.mat, a video file, or an image folder with times.csv")
      ->required();
  a->source.addOptions(*c);
  c->add_option("--out", a->out, "refined rotations (CSV, the prior's timestamps)")->required();
  c->add_option("--report", a->report, "registration report (JSON)");
  c->add_option("--time-offset", a->time_offset, "camera clock offset in seconds, or auto")
      ->check(timeOffsetValidator);
  c->add_option("--features", a->features, "feature detector: orb (default), akaze or sift")
      ->check(CLI::IsMember({"orb", "akaze", "sift"}));
  addLensCalibrationOptions(*c, a->calibrate_lens, a->lens_out, true);
  c->add_option("--threads", a->threads, "worker threads (0: one per core)")
      ->check(CLI::Range(0u, 256u));
  a->camera.addOptions(*c);
  return [a] { return runRefine(*a); };
}

}  // namespace ukfpano::app
