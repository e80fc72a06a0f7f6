#include "ukfpano/render/frame_rotations.hpp"

#include <numeric>

#include "ukfpano/filter/interpolation.hpp"

namespace ukfpano::render {

glm::mat3 toMat3(const Quat& q) {
  const Mat3 R = q.normalized().toRotationMatrix();
  glm::mat3 m;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) m[c][r] = float(R(r, c));
  return m;
}

MatchedFrames matchFrames(const std::vector<double>& ts, const RotationLog& log, double offset_s,
                          double max_gap_s) {
  MatchedFrames out;
  std::vector<std::uint32_t> order(ts.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return ts[a] < ts[b]; });
  for (std::uint32_t k : order) {
    const double t = ts[k] - offset_s;
    if (log.size() == 0 || t < log.t.front() || t > log.t.back()) {
      ++out.outside_range;
      continue;
    }
    const auto q = interpolateRotation(log, t, max_gap_s);
    if (!q) {
      ++out.in_gap;
      continue;
    }
    out.frame_index.push_back(k);
    out.R_world_cam.push_back(toMat3(*q));
  }
  return out;
}

}  // namespace ukfpano::render
