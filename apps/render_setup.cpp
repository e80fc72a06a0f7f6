#include "render_setup.hpp"

#include <chrono>
#include <cstdio>
#include <thread>

#include "inputs.hpp"
#include "ukfpano/filter/ensure.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/media/strip_writer.hpp"
#include "ukfpano/render/cpu_renderer.hpp"

namespace ukfpano::app {

render::FrameStack toFrameStack(io::CameraFrames&& frames) {
  render::FrameStack s;
  s.width = frames.width;
  s.height = frames.height;
  s.rgba = std::move(frames.rgba);
  s.ts = std::move(frames.ts);
  return s;
}

io::CameraFrames toCameraFrames(const render::FrameStack& frames) {
  return {frames.width, frames.height, frames.rgba, frames.ts};
}

void RotationSource::addOptions(CLI::App& c) {
  auto* r = c.add_option("--rotations", rotations, "orientation CSV written by `ukfpano estimate`");
  auto* v = c.add_option("--vicon", vicon, "Vicon file viconRotN.mat");
  auto* i = c.add_option("--imu", imu, "raw IMU file imuRawN.mat (filtered with the defaults)");
  r->excludes(v)->excludes(i);
  v->excludes(i);
}

RotationLog RotationSource::load() const {
  const int given = !rotations.empty() + !vicon.empty() + !imu.empty();
  if (given != 1)
    throw CLI::ValidationError("rotations", "give exactly one of --rotations, --vicon, --imu");
  if (!rotations.empty()) return io::loadRotationCsv(rotations);
  if (!vicon.empty()) {
    std::vector<FaultInterval> faults;
    RotationLog log = loadViconChecked(vicon, faults);
    if (!faults.empty()) printFaultSummary("vicon", faults, log.t.front());
    return log;
  }
  const PreparedImu prepared = loadImu(imu, io::defaultCalibration());
  if (!prepared.faults.empty())
    printFaultSummary("imu", prepared.faults, prepared.samples.front().t);
  std::fprintf(stderr, "imu: filtering %zu samples (UKF, shipped parameters)\n",
               prepared.samples.size());
  return runFilter(prepared, io::defaultFilterParams(), FilterMode::kUkf).asRotationLog();
}

void CameraOptions::addOptions(CLI::App& c) {
  c.add_option("--camera", kind, "camera model: pinhole (default) or equiangular")
      ->check(CLI::IsMember({"pinhole", "equiangular"}));
  c.add_option("--fx", fx, "focal length x (pinhole: px; equiangular: px per radian)");
  c.add_option("--fy", fy, "focal length y");
  c.add_option("--cx", cx, "principal point column");
  c.add_option("--cy", cy, "principal point row");
}

render::CameraModel CameraOptions::model(int width, int height, const std::string& source) const {
  render::CameraModel m = *render::parseCameraKind(kind) == render::CameraKind::kPinhole
                              ? render::defaultPinhole()
                              : render::defaultEquiangular();
  const bool intrinsics = fx || fy || cx || cy;
  if ((width != m.width || height != m.height) && !intrinsics)
    throw io::InputError(source, "frames are " + std::to_string(width) + " x " +
                                     std::to_string(height) + " but the default " + kind +
                                     " model is for 320 x 240: give --fx --fy --cx --cy");
  const float sx = float(width) / float(m.width), sy = float(height) / float(m.height);
  m.width = width;
  m.height = height;
  m.fx = fx.value_or(m.fx * sx);
  m.fy = fy.value_or(m.fy * sy);
  m.cx = cx.value_or((width - 1) * 0.5f);
  m.cy = cy.value_or((height - 1) * 0.5f);
  return m;
}

std::string panoramaXmp(const render::PanoramaSpec& pano) {
  return pano.projection == render::Projection::kEquirect
             ? media::photoSphereXmp(pano.width, pano.height)
             : std::string();
}

void BackendOptions::addOptions(CLI::App& c) {
  c.add_flag("--cpu", cpu, "use the CPU reference renderer instead of Vulkan");
  c.add_option("--device", device, "Vulkan device index (see `ukfpano devices`)");
  c.add_flag("--validation", validation, "enable the Khronos validation layer");
}

Backend::Backend(const BackendOptions& o) {
  if (o.cpu) {
    std::fprintf(stderr, "renderer: CPU reference (%u threads)\n",
                 std::max(1u, std::thread::hardware_concurrency()));
    return;
  }
  context_ =
      std::make_unique<render::VulkanContext>(render::ContextOptions{o.device, o.validation});
  render::GpuRenderOptions gpu_options;
  gpu_options.progress = [this](std::size_t done, std::size_t total) {
    reportProgress(done, total);
  };
  gpu_ = std::make_unique<render::GpuRenderer>(*context_, gpu_options);
  std::fprintf(stderr, "renderer: Vulkan on %s\n", context_->deviceName().c_str());
}

Backend::~Backend() = default;

std::string Backend::deviceName() const {
  return context_ ? context_->deviceName() : std::string("CPU reference");
}

namespace {

constexpr int kOneGoWidth = render::kMaxPanoramaSide, kOneGoHeight = render::kMaxPanoramaSide / 2;

}  // namespace

void Backend::reportProgress(std::size_t done, std::size_t total) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  const int percent = int(100 * done / std::max<std::size_t>(total, 1));
  if (elapsed < 1.0 || percent < reported_percent_ + 10) return;
  std::fprintf(stderr, "render: %d %% (%.1f s)\n", percent, elapsed);
  reported_percent_ = percent;
}

render::Rgba8Image Backend::render(const render::CompositeJob& job, render::RenderStats* stats) {
  started_ = std::chrono::steady_clock::now();
  reported_percent_ = 0;
  UKFPANO_ENSURE(job.pano.width <= kOneGoWidth && job.pano.height <= kOneGoHeight);
  if (gpu_) return gpu_->render(job, job.fullRegion(), stats);
  return render::renderCpu(job, job.fullRegion(), 0, stats);
}

double Backend::renderToFile(const render::CompositeJob& job, const std::filesystem::path& out,
                             const Bands& bands, render::RenderStats* stats) {
  const int W = job.pano.width, H = job.pano.height;
  if (!bands.force && W <= kOneGoWidth && H <= kOneGoHeight) {
    const render::Rgba8Image img = render(job, stats);
    media::writeImage(out, img, 92, panoramaXmp(job.pano));
    return double(img.coveredPixels()) / (double(W) * H);
  }
  UKFPANO_ENSURE(bands.rows > 0 && bands.region_width > 0);
  started_ = std::chrono::steady_clock::now();
  reported_percent_ = 100;  // bands report themselves
  const int rows = std::min(bands.rows, kOneGoHeight);
  const int region_w = std::min(bands.region_width, kOneGoWidth);
  media::StripWriter writer(out, W, H, 92, panoramaXmp(job.pano));
  std::size_t covered = 0;
  const int band_count = (H + rows - 1) / rows;
  for (int b = 0; b < band_count; ++b) {
    const int y0 = b * rows, h = std::min(rows, H - y0);
    std::fprintf(stderr, "render: band %d/%d (rows %d-%d of %d)\n", b + 1, band_count, y0,
                 y0 + h - 1, H);
    render::Rgba8Image band(W, h);
    for (int x0 = 0; x0 < W; x0 += region_w) {
      const render::Region r{x0, y0, std::min(region_w, W - x0), h};
      const render::Rgba8Image part =
          gpu_ ? gpu_->render(job, r, stats) : render::renderCpu(job, r, 0, stats);
      for (int y = 0; y < h; ++y)
        std::copy_n(part.at(0, y), std::size_t(r.width) * 4, band.at(x0, y));
    }
    covered += band.coveredPixels();
    writer.write(band);
  }
  writer.commit();
  return double(covered) / (double(W) * H);
}

}  // namespace ukfpano::app
