#include "render_setup.hpp"

#include <algorithm>
#include <cstdio>

#include "imu_orientation.hpp"
#include "inputs.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/imu_formats.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/lens_file.hpp"

namespace ukfpano::app {

void RotationSource::addOptions(CLI::App& c) {
  CLI::Option_group* g = c.add_option_group("rotations", "exactly one source of rotations");
  g->add_option("--rotations", rotations, "orientation CSV written by `ukfpano estimate`");
  g->add_option("--vicon", vicon, "Vicon file viconRotN.mat");
  CLI::Option* imu_option = g->add_option(
      "--imu", imu, std::string("IMU log, filtered with the defaults: ") + kImuFormatsHelp);
  g->require_option(1);
  addImuToCamOption(c, imu_to_cam)->needs(imu_option);
  addSmoothOption(c, smooth)->needs(imu_option);
}

RotationLog RotationSource::load(std::vector<FaultInterval>* imu_faults,
                                 const align::FrameDigest* frames,
                                 const render::CameraModel* camera,
                                 std::optional<double>* gyro_offset_s) const {
  if (!rotations.empty()) return io::loadRotationCsv(rotations);
  if (!vicon.empty()) {
    std::vector<FaultInterval> faults;
    RotationLog log = io::loadViconChecked(vicon, faults);
    if (!faults.empty()) printFaultSummary("vicon", faults, log.t.front());
    return log;
  }
  PreparedImu prepared = io::loadPreparedImu(imu, Calibration::shipped());
  orientImu(prepared, imu_to_cam, frames, camera, nullptr, gyro_offset_s);
  if (!prepared.faults.empty())
    printFaultSummary("imu", prepared.faults, prepared.samples.front().t);
  if (imu_faults) *imu_faults = prepared.faults;
  const Smoothing smoothing = smoothingOption(smooth);
  std::fprintf(stderr, "imu: filtering %zu samples (UKF%s, shipped parameters)\n",
               prepared.samples.size(), smoothing == Smoothing::kRts ? ", smoothed" : "");
  return runFilter(prepared, FilterParams{}, FilterMode::kUkf, smoothing).asRotationLog();
}

void CameraOptions::addOptions(CLI::App& c) {
  CLI::Option* camera =
      c.add_option("--camera", kind, "camera model: pinhole (default) or equiangular")
          ->check(CLI::IsMember({"pinhole", "equiangular"}));
  CLI::Option* f_x =
      c.add_option("--fx", fx, "focal length x (pinhole: px; equiangular: px per radian)");
  CLI::Option* f_y = c.add_option("--fy", fy, "focal length y");
  CLI::Option* c_x = c.add_option("--cx", cx, "principal point column");
  CLI::Option* c_y = c.add_option("--cy", cy, "principal point row");
  c.add_option("--lens", lens,
               "OpenCV calibration file (YAML, JSON or XML as calibrateCamera or "
               "fisheye::calibrate samples write it): the whole camera, instead of --camera "
               "and --fx --fy --cx --cy")
      ->excludes(camera)
      ->excludes(f_x)
      ->excludes(f_y)
      ->excludes(c_x)
      ->excludes(c_y);
}

bool CameraOptions::lacksModelFor(int width, int height) const {
  // Both default models (pinhole, equiangular) are for 320 x 240 frames.
  const render::CameraModel m = render::defaultPinhole();
  return lens.empty() && !givesIntrinsics() && (width != m.width || height != m.height);
}

render::CameraModel CameraOptions::model(int width, int height, const std::string& source) const {
  if (!lens.empty()) {
    const render::CameraModel m = media::readLensFile(lens);
    if (m.width != width || m.height != height)
      throw io::InputError(lens, "is for " + std::to_string(m.width) + " x " +
                                     std::to_string(m.height) + " frames, but " + source +
                                     " holds " + std::to_string(width) + " x " +
                                     std::to_string(height));
    std::fprintf(stderr, "lens: %s, %s %d x %d, fx %.2f fy %.2f cx %.2f cy %.2f\n", lens.c_str(),
                 render::toString(m.kind), m.width, m.height, double(m.fx), double(m.fy),
                 double(m.cx), double(m.cy));
    return m;
  }
  render::CameraModel m = *render::parseCameraKind(kind) == render::CameraKind::kPinhole
                              ? render::defaultPinhole()
                              : render::defaultEquiangular();
  if (lacksModelFor(width, height))
    throw io::InputError(source, "frames are " + std::to_string(width) + " x " +
                                     std::to_string(height) + " but the default " + kind +
                                     " model is for 320 x 240: give --fx --fy --cx --cy or --lens");
  const float sx = float(width) / float(m.width), sy = float(height) / float(m.height);
  m.width = width;
  m.height = height;
  m.fx = fx.value_or(m.fx * sx);
  m.fy = fy.value_or(m.fy * sy);
  m.cx = cx.value_or((width - 1) * 0.5f);
  m.cy = cy.value_or((height - 1) * 0.5f);
  if (const auto problem = render::cameraModelProblem(m))
    throw io::InputError(source, "the camera model (fx " + std::to_string(m.fx) + ", fy " +
                                     std::to_string(m.fy) + ", cx " + std::to_string(m.cx) +
                                     ", cy " + std::to_string(m.cy) + ") does not fit " +
                                     std::to_string(width) + " x " + std::to_string(height) +
                                     " frames: " + *problem);
  return m;
}

render::CameraModel CameraOptions::synthModel(const std::string& source) const {
  if (lens.empty()) return model(320, 240, source);
  const render::CameraModel m = media::readLensFile(lens);
  return model(m.width, m.height, source);
}

void BackendOptions::addOptions(CLI::App& c) {
  c.add_flag("--cpu", cpu, "use the CPU reference renderer instead of Vulkan");
  c.add_option("--device", device, "Vulkan device index (see `ukfpano devices`)")
      ->check(CLI::NonNegativeNumber);
  c.add_flag("--validation", validation, "enable the Khronos validation layer");
  c.add_option("--upload", upload,
               "how frames reach the GPU: auto (default: host-visible where the device has "
               "host-visible device-local memory, else staged), host-visible or staged")
      ->check(CLI::IsMember({"auto", "host-visible", "staged"}));
}

void ProgressLine::restart() {
  elapsed_.restart();
  reported_percent_ = 0;
}

void ProgressLine::operator()(std::size_t done, std::size_t total) {
  const double elapsed = elapsed_.seconds();
  const int percent = int(100 * done / std::max<std::size_t>(total, 1));
  if (elapsed < 1.0 || percent < reported_percent_ + 10) return;
  std::fprintf(stderr, "%s: %d %% (%.1f s)\n", label_, percent, elapsed);
  reported_percent_ = percent;
}

void addBlendOption(CLI::App& c, std::string& blend) {
  c.add_option("--blend", blend,
               "feather (default), latest, or multiband (Burt-Adelson multi-band blending; "
               "whole panoramas only)")
      ->check(CLI::IsMember({"latest", "feather", "multiband"}));
}

std::optional<std::string> blendProblem(const std::string& blend, const render::PanoramaSpec& pano,
                                        bool banded, bool video) {
  if (render::parseBlend(blend) != render::Blend::kMultiband) return std::nullopt;
  if (video)
    return "--blend multiband: not with --video (the growing panorama adds frames as they are)";
  if (banded || !render::fitsOneGo(pano))
    return "--blend multiband: the panorama must render in one go (at most 16384 x 8192, no "
           "--banded)";
  return std::nullopt;
}

std::unique_ptr<render::Renderer> openRenderer(const BackendOptions& o, ProgressLine* progress) {
  render::RendererOptions options;
  options.cpu = o.cpu;
  options.device = o.device;
  options.validation = o.validation;
  options.frame_budget_bytes = o.frame_budget_bytes;
  options.upload = *render::parseFrameUpload(o.upload);
  if (progress)
    options.progress = [progress](std::size_t done, std::size_t total) {
      (*progress)(done, total);
    };
  std::unique_ptr<render::Renderer> r = render::makeRenderer(options);
  std::fprintf(stderr, "renderer: %s\n", r->description().c_str());
  return r;
}

double stitchToFile(render::Renderer& renderer, const render::CompositeJob& job,
                    media::PanoramaFile& file, const render::BandOptions& bands,
                    ProgressLine& progress, render::RenderStats* stats) {
  progress.restart();
  const double covered = render::stitchInto(
      renderer, job, file, bands, stats, [&](int band, int count, int y0, int height) {
        progress.mute();
        std::fprintf(stderr, "render: band %d/%d (rows %d-%d of %d)\n", band + 1, count, y0,
                     y0 + height - 1, job.pano.height);
      });
  file.commit();
  return covered;
}

}  // namespace ukfpano::app
