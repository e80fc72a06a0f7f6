#include "coarse_focal.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "text_format.hpp"
#include "ukfpano/core/parallel.hpp"

namespace ukfpano::align::detail {
namespace {

using detail::kRad;
/// A pair turns by at least this (so the motion dominates the prior's relative error, ~0.3 deg
/// between consecutive UKF frames) and by at most this fraction of the starting lens' half
/// diagonal field (so the frames still overlap), within kMaxPartnerSteps frames.
constexpr double kMinTurnDeg = 2.0;
constexpr double kMaxTurnOfHalfField = 0.5;
constexpr std::size_t kMaxPartnerSteps = 60;
constexpr std::size_t kMaxPairs = 32;
constexpr std::size_t kMaxMatches = 4000;  ///< spread evenly over the pairs' matches
constexpr std::size_t kMinMatches = 60;
/// Matches are searched within this fraction of the frame diagonal of the prediction.
constexpr double kWindowOfDiagonal = 0.1;
/// Prediction errors are truncated here (fraction of the diagonal): wrong matches count once.
constexpr double kTruncationOfDiagonal = 0.01;
/// The focal grid: start / kRange to start * kRange in steps of kStep (relative).
constexpr double kRange = 4.0;
constexpr double kStep = 0.01;
constexpr int kGoldenSteps = 24;

struct Match {
  Eigen::Matrix3d R_j_i;
  Eigen::Vector2d px_i, px_j;
};

double cost(const std::vector<Match>& matches, const LensIntrinsics& lens, double truncation2) {
  double c = 0;
  for (const Match& m : matches) {
    Eigen::Vector3d a;
    double uv[2];
    unitRay(lens.family, lens.focal_px, 0.0, lens.cx, lens.cy, m.px_i.x(), m.px_i.y(), a.data());
    const Eigen::Vector3d d = m.R_j_i * a;
    if (!projectDirection(lens.family, lens.focal_px, 0.0, lens.cx, lens.cy, d.data(), uv)) {
      c += truncation2;
      continue;
    }
    c += std::min(truncation2, std::pow(uv[0] - m.px_j.x(), 2) + std::pow(uv[1] - m.px_j.y(), 2));
  }
  return c;
}

}  // namespace

Result<CoarseFocal> coarseFocal(const std::vector<FrameFeatures>& features,
                                const std::vector<Eigen::Matrix3d>& R_world_cam,
                                const LensIntrinsics& start, int width, int height,
                                const RegistrationOptions& o, unsigned threads) {
  const std::size_t n = R_world_cam.size();
  LensIntrinsics lens = start;
  lens.k1 = 0;
  double corner[3], axis[3];
  unitRay(lens.family, lens.focal_px, 0.0, lens.cx, lens.cy, -0.5, -0.5, corner);
  unitRay(lens.family, lens.focal_px, 0.0, lens.cx, lens.cy, lens.cx, lens.cy, axis);
  const double half_field = std::acos(
      std::clamp(corner[0] * axis[0] + corner[1] * axis[1] + corner[2] * axis[2], -1.0, 1.0));
  const double max_turn = kMaxTurnOfHalfField * half_field;

  // Each frame's first later partner that has turned by kMinTurnDeg, if within max_turn.
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n && j - i <= kMaxPartnerSteps; ++j) {
      const double turn = Eigen::AngleAxisd(R_world_cam[j].transpose() * R_world_cam[i]).angle();
      if (turn < kMinTurnDeg * kRad) continue;
      if (turn <= max_turn) pairs.emplace_back(i, j);
      break;
    }
  if (pairs.size() > kMaxPairs) {
    std::vector<std::pair<std::size_t, std::size_t>> spread;
    for (std::size_t k = 0; k < kMaxPairs; ++k)
      spread.push_back(pairs[k * pairs.size() / kMaxPairs]);
    pairs = std::move(spread);
  }
  if (pairs.empty())
    return Failure{"no two frames turn by " + std::to_string(int(kMinTurnDeg)) +
                   " deg (and still overlap) by the prior: too little rotation to measure the "
                   "focal length"};

  const double diagonal = std::hypot(double(width), double(height));
  std::vector<std::vector<Match>> per_pair(pairs.size());
  parallelFor(pairs.size(), threads, [&](std::size_t p) {
    const auto [i, j] = pairs[p];
    const Eigen::Matrix3d R_j_i = R_world_cam[j].transpose() * R_world_cam[i];
    std::vector<std::optional<cv::Point2f>> predicted(features[i].size());
    for (std::size_t k = 0; k < features[i].size(); ++k) {
      Eigen::Vector3d a;
      double uv[2];
      unitRay(lens.family, lens.focal_px, 0.0, lens.cx, lens.cy, double(features[i].px[k].x),
              double(features[i].px[k].y), a.data());
      const Eigen::Vector3d d = R_j_i * a;
      if (projectDirection(lens.family, lens.focal_px, 0.0, lens.cx, lens.cy, d.data(), uv))
        predicted[k] = cv::Point2f(float(uv[0]), float(uv[1]));
    }
    for (const auto& [qi, qj] : matchFeatures(features[i], features[j], predicted,
                                              float(kWindowOfDiagonal * diagonal), o.ratio)) {
      const cv::Point2f a = features[i].px[std::size_t(qi)], b = features[j].px[std::size_t(qj)];
      per_pair[p].push_back({R_j_i, Eigen::Vector2d(a.x, a.y), Eigen::Vector2d(b.x, b.y)});
    }
  });
  std::vector<Match> all;
  for (const auto& m : per_pair) all.insert(all.end(), m.begin(), m.end());
  CoarseFocal out;
  out.pairs = pairs.size();
  out.matches = all.size();
  if (all.size() < kMinMatches)
    return Failure{"only " + std::to_string(all.size()) + " matches between frames " +
                   std::to_string(int(kMinTurnDeg)) +
                   " deg apart: too few to measure the focal "
                   "length"};
  std::vector<Match> used;
  for (std::size_t k = 0; k < std::min(all.size(), kMaxMatches); ++k)
    used.push_back(all[k * all.size() / std::min(all.size(), kMaxMatches)]);

  const double truncation2 = std::pow(kTruncationOfDiagonal * diagonal, 2);
  const int steps = int(std::ceil(2.0 * std::log(kRange) / std::log1p(kStep)));
  auto focalAt = [&](double step) {
    return start.focal_px / kRange * std::exp(step * std::log1p(kStep));
  };
  auto costAt = [&](double focal) {
    LensIntrinsics l = lens;
    l.focal_px = focal;
    return cost(used, l, truncation2);
  };
  std::vector<double> grid(std::size_t(steps) + 1);
  parallelFor(grid.size(), threads, [&](std::size_t s) { grid[s] = costAt(focalAt(double(s))); });
  const std::size_t best = std::size_t(std::min_element(grid.begin(), grid.end()) - grid.begin());
  if (best == 0 || best == grid.size() - 1)
    return Failure{"the focal length that fits the prior's rotations lies outside " +
                   std::to_string(int(focalAt(0))) + "-" +
                   std::to_string(int(focalAt(double(steps)))) + " px"};
  // Golden section on the grid cell around the minimum.
  double lo = double(best) - 1, hi = double(best) + 1;
  const double g = (std::sqrt(5.0) - 1) / 2;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double c1 = costAt(focalAt(x1)), c2 = costAt(focalAt(x2));
  for (int k = 0; k < kGoldenSteps; ++k) {
    if (c1 < c2) {
      hi = x2;
      x2 = x1;
      c2 = c1;
      x1 = hi - g * (hi - lo);
      c1 = costAt(focalAt(x1));
    } else {
      lo = x1;
      x1 = x2;
      c1 = c2;
      x2 = lo + g * (hi - lo);
      c2 = costAt(focalAt(x2));
    }
  }
  out.focal_px = focalAt(0.5 * (lo + hi));
  return out;
}

}  // namespace ukfpano::align::detail
