#include "ukfpano/filter/interpolation.hpp"

#include <algorithm>

namespace ukfpano {

std::optional<Quat> interpolateRotation(const RotationLog& log, double t, double max_gap_s) {
  if (log.size() == 0 || t < log.t.front() || t > log.t.back()) return std::nullopt;
  auto it = std::upper_bound(log.t.begin(), log.t.end(), t);
  std::size_t hi =
      it == log.t.end() ? log.size() - 1 : static_cast<std::size_t>(it - log.t.begin());
  std::size_t lo = hi == 0 ? 0 : hi - 1;
  if (log.t[hi] <= t) lo = hi;  // t is the last stamp
  while (!log.valid[lo]) {
    if (lo == 0) return std::nullopt;
    --lo;
  }
  while (!log.valid[hi]) {
    if (++hi == log.size()) return std::nullopt;
  }
  if (log.t[hi] - log.t[lo] > max_gap_s) return std::nullopt;
  if (hi == lo) return log.q_world_body[lo];
  const double s = (t - log.t[lo]) / (log.t[hi] - log.t[lo]);
  return slerp(log.q_world_body[lo], log.q_world_body[hi], std::clamp(s, 0.0, 1.0));
}

}  // namespace ukfpano
