#include "render_setup.hpp"

#include <chrono>
#include <cstdio>
#include <thread>

#include "inputs.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/json_io.hpp"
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
  gpu_ = std::make_unique<render::GpuRenderer>(*context_);
  std::fprintf(stderr, "renderer: Vulkan on %s\n", context_->deviceName().c_str());
}

Backend::~Backend() = default;

std::string Backend::deviceName() const {
  return context_ ? context_->deviceName() : std::string("CPU reference");
}

render::Rgba8Image Backend::render(const render::CompositeJob& job, render::RenderStats* stats,
                                   bool progress) {
  // Regions of at most 16384 x 8192: within lavapipe's image and allocation limits.
  constexpr int kRegionW = render::kMaxPanoramaSide, kRegionH = render::kMaxPanoramaSide / 2;
  const int nx = (job.pano.width + kRegionW - 1) / kRegionW;
  const int ny = (job.pano.height + kRegionH - 1) / kRegionH;
  if (nx * ny == 1 && !progress) {
    if (gpu_) return gpu_->render(job, job.fullRegion(), stats);
    const auto t0 = std::chrono::steady_clock::now();
    render::Rgba8Image img = render::renderCpu(job, job.fullRegion());
    if (stats)
      stats->gpu_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return img;
  }
  render::Rgba8Image out(job.pano.width, job.pano.height);
  int done = 0;
  for (int ry = 0; ry < ny; ++ry)
    for (int rx = 0; rx < nx; ++rx) {
      const render::Region r{rx * kRegionW, ry * kRegionH,
                             std::min(kRegionW, job.pano.width - rx * kRegionW),
                             std::min(kRegionH, job.pano.height - ry * kRegionH)};
      if (progress)
        std::fprintf(stderr, "render: region %d/%d (%d x %d at %d,%d)\n", ++done, nx * ny, r.width,
                     r.height, r.x, r.y);
      const auto t0 = std::chrono::steady_clock::now();
      const render::Rgba8Image part =
          gpu_ ? gpu_->render(job, r, stats) : render::renderCpu(job, r);
      if (!gpu_ && stats)
        stats->gpu_s +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (int y = 0; y < r.height; ++y)
        std::copy_n(part.at(0, y), std::size_t(r.width) * 4, out.at(r.x, r.y + y));
    }
  return out;
}

}  // namespace ukfpano::app
