// The streaming filter from docs/filter.md, on the built-in simulator: links ukfpano::filter
// only (Eigen; no Vulkan, no OpenCV).
#include <cstdio>

#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/orientation_filter.hpp"
#include "ukfpano/filter/simulator.hpp"

int main() {
  const ukfpano::SimulatedRecording sim = ukfpano::simulateImu();
  const ukfpano::Calibration calib = ukfpano::Calibration::datasheet();  // the simulator's
  ukfpano::OrientationFilter filter(ukfpano::tunedFilterParams());
  ukfpano::RotationLog log;
  for (std::size_t k = 0; k < sim.raw.size(); ++k) {
    const ukfpano::ImuSample s =
        ukfpano::calibrateSample(sim.raw.t[k], sim.raw.counts[k], calib, {373.5, 375.5, 369.6});
    const ukfpano::OrientationEstimate e = filter.update(s.t, s.gyro_rad_s, s.accel_g);
    log.t.push_back(e.t);
    log.q_world_body.push_back(e.q_world_body);
    log.valid.push_back(true);
  }
  const auto m = ukfpano::evaluate(log, sim.truth);
  if (!m) return 1;
  std::printf("stream_filter: %zu samples, %.2f deg geodesic mean vs truth\n", log.size(),
              m->geodesic_mean_deg);
  return m->geodesic_mean_deg < 5.0 ? 0 : 1;
}
