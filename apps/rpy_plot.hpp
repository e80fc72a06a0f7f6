#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano::app {

struct PlotSeries {
  std::string label;
  const RotationLog* rotations;
  double time_shift_s = 0.0;  ///< added to t (puts Vicon on the IMU clock)
  double heading_rad = 0.0;   ///< world-z rotation applied before plotting
};

/// Heading offset of an evaluation in radians, for PlotSeries::heading_rad.
double headingRad(const std::optional<Metrics>& m);

/// Three stacked panels (roll, pitch, yaw in degrees against seconds from `t0`), one colour
/// per series with a legend; written atomically as PNG, JPEG or TIFF by extension
/// (media::writeImage, which refuses any other).
void writeRpyPlot(const std::filesystem::path& path, const std::string& title,
                  const std::vector<PlotSeries>& series, double t0);

}  // namespace ukfpano::app
