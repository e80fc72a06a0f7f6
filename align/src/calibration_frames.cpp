#include "calibration_frames.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "text_format.hpp"
#include "ukfpano/filter/interpolation.hpp"

namespace ukfpano::align::detail {
namespace {

/// Fewer turning frames than this: calibrate on every frame (their refusal says why).
constexpr std::size_t kMinTurningFrames = 3;
using detail::kRad;

}  // namespace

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
  // Time order: the turn is a run of frames consecutive in capture time.
  std::vector<std::size_t> order(ts.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return ts[a] < ts[b]; });
  const std::vector<double> rate = priorTurnRates(ts, prior, time_offset_s, o);
  std::size_t with_prior = 0, peak = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    with_prior += interpolateRotation(prior, ts[order[k]] - time_offset_s, o.max_gap_s) ? 1 : 0;
    if (rate[order[k]] > rate[order[peak]]) peak = k;
  }
  if (order.empty() || !(rate[order[peak]] > 0)) return std::nullopt;
  const double bound = o.calibration_min_rate_of_peak * rate[order[peak]];
  std::size_t first = peak, last = peak;
  while (first > 0 && rate[order[first - 1]] >= bound) --first;
  while (last + 1 < order.size() && rate[order[last + 1]] >= bound) ++last;
  const std::size_t count = last - first + 1;
  if (count == with_prior || count < kMinTurningFrames) return std::nullopt;
  std::vector<std::size_t> turning(order.begin() + std::ptrdiff_t(first),
                                   order.begin() + std::ptrdiff_t(last + 1));
  std::sort(turning.begin(), turning.end());
  // A run that turns the optical axis too little to calibrate on is the prior's noise, not a
  // turn (a slow pan's rates scatter with the prior's jitter): then every frame.
  std::vector<Eigen::Vector3d> axes;
  for (std::size_t k : turning)
    if (const auto q = interpolateRotation(prior, ts[k] - time_offset_s, o.max_gap_s))
      axes.push_back(q->toRotationMatrix().col(0));
  double min_cos = 1.0;
  for (std::size_t i = 0; i < axes.size(); ++i)
    for (std::size_t j = i + 1; j < axes.size(); ++j)
      min_cos = std::min(min_cos, axes[i].dot(axes[j]));
  if (std::acos(std::clamp(min_cos, -1.0, 1.0)) < o.calibration_min_turn_deg * kRad)
    return std::nullopt;
  return turning;
}

}  // namespace ukfpano::align::detail
