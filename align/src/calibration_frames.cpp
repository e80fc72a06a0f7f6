#include "calibration_frames.hpp"

#include <Eigen/Geometry>
#include <algorithm>

#include "ukfpano/filter/interpolation.hpp"

namespace ukfpano::align::detail {

std::vector<double> priorTurnRates(const std::vector<double>& ts, const RotationLog& prior,
                                   double time_offset_s, const RegistrationOptions& o) {
  std::vector<double> rate(ts.size(), 0.0);
  if (prior.size() < 2) return rate;
  const double half = 0.5 * o.calibration_rate_window_s;
  for (std::size_t k = 0; k < ts.size(); ++k) {
    const double t = ts[k] - time_offset_s;
    if (!interpolateRotation(prior, t, o.max_gap_s)) continue;
    const double t0 = std::max(t - half, prior.t.front()), t1 = std::min(t + half, prior.t.back());
    const auto q0 = interpolateRotation(prior, t0, o.max_gap_s);
    const auto q1 = interpolateRotation(prior, t1, o.max_gap_s);
    if (!q0 || !q1 || !(t1 > t0)) continue;
    rate[k] = Eigen::AngleAxisd(q0->conjugate() * *q1).angle() / (t1 - t0);
  }
  return rate;
}

std::optional<std::vector<std::size_t>> turningFrames(const std::vector<double>& ts,
                                                      const RotationLog& prior,
                                                      double time_offset_s,
                                                      const RegistrationOptions& o) {
  const std::vector<double> rate = priorTurnRates(ts, prior, time_offset_s, o);
  const double peak = rate.empty() ? 0.0 : *std::max_element(rate.begin(), rate.end());
  if (!(peak > 0)) return std::nullopt;
  std::vector<std::size_t> turning;
  bool all = true;
  for (std::size_t k = 0; k < ts.size(); ++k) {
    if (rate[k] >= o.calibration_min_rate_of_peak * peak)
      turning.push_back(k);
    else if (interpolateRotation(prior, ts[k] - time_offset_s, o.max_gap_s))
      all = false;
  }
  if (all) return std::nullopt;
  return turning;
}

}  // namespace ukfpano::align::detail
