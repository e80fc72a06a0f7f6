// The streaming filter from docs/filter.md on a known motion (a steady 0.5 rad/s roll with
// gravity as the only specific force): links ukfpano::filter only (Eigen; no Vulkan, no
// OpenCV).
#include <cmath>
#include <cstdio>

#include "ukfpano/filter.hpp"

int main() {
  constexpr double kRate = 100.0, kRoll_rad_s = 0.5;
  ukfpano::OrientationFilter filter;  // FilterParams{}: the shipped, tuned parameters
  ukfpano::RotationLog estimate, truth;
  for (int k = 0; k < 2000; ++k) {
    const double t = k / kRate;
    const ukfpano::Quat q(Eigen::AngleAxisd(kRoll_rad_s * t, ukfpano::Vec3::UnitX()));
    const ukfpano::Vec3 accel_g = q.conjugate() * ukfpano::Vec3::UnitZ();
    const ukfpano::OrientationEstimate e =
        filter.update(t, ukfpano::Vec3(kRoll_rad_s, 0, 0), accel_g);
    estimate.t.push_back(t);
    estimate.q_world_body.push_back(e.q_world_body);
    estimate.valid.push_back(true);
    truth.t.push_back(t);
    truth.q_world_body.push_back(q);
    truth.valid.push_back(true);
  }
  const auto m = ukfpano::evaluate(estimate, truth);
  if (!m) return 1;
  std::printf("stream_filter: %zu samples, %.3f deg geodesic mean vs truth\n", estimate.size(),
              m->geodesic_mean_deg);
  return m->geodesic_mean_deg < 1.0 ? 0 : 1;
}
