#include "inputs.hpp"

#include <cstdio>

#include "render_setup.hpp"
#include "ukfpano/filter/faults.hpp"
#include "ukfpano/filter/prepare.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/imu_formats.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/frame_source.hpp"

namespace ukfpano::app {

CLI::Option* addSmoothOption(CLI::App& c, std::string& value) {
  return c
      .add_option("--smooth", value,
                  "smooth the whole recording after filtering (unscented RTS smoother, uses "
                  "every sample for every orientation): on (default) or off (the causal filter)")
      ->check(CLI::IsMember({"on", "off"}));
}

FrameStack loadCameraFrames(const std::filesystem::path& path) {
  ProgressLine progress("load");
  return media::loadFrames(
      path, [&](std::size_t read, std::size_t declared) { progress(read, declared); });
}

TrainingSet loadTrainingSet(const std::filesystem::path& imu, const std::filesystem::path& vicon) {
  std::vector<FaultInterval> ignored;
  return {imu.stem().string(), io::loadEse650Imu(imu), io::loadViconChecked(vicon, ignored)};
}

Calibration calibrationOrDefault(const std::string& path) {
  return path.empty() ? Calibration::shipped()
                      : io::calibrationFromJson(io::readJsonFile(path), path);
}

FilterParams filterParamsOrDefault(const std::string& path) {
  return path.empty() ? FilterParams{} : io::filterParamsFromJson(io::readJsonFile(path), path);
}

void printFaultSummary(const std::string& label, const std::vector<FaultInterval>& faults,
                       double t0) {
  std::fprintf(stderr, "%s: %zu fault interval%s detected\n", label.c_str(), faults.size(),
               faults.size() == 1 ? "" : "s");
  for (const FaultInterval& f : faults)
    std::fprintf(stderr, "  %-5s %-8s %-12s t=%8.3f..%8.3f s  (%zu %s)\n", f.source.c_str(),
                 f.channel.c_str(), f.kind.c_str(), f.t_start - t0, f.t_end - t0, f.count,
                 f.source == "imu" ? "samples" : "frames");
}

}  // namespace ukfpano::app
