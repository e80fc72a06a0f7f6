#include "frame_pairs.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <numbers>
#include <random>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"

namespace ukfpano::align::detail {
namespace {

constexpr int kGridCols = 8, kGridRows = 6;

/// Grid points over frame i that frame j sees (of kGridCols x kGridRows), or any count at most
/// `floor` once the count cannot exceed it.
int overlapCount(const std::vector<Eigen::Vector3f>& grid, const Eigen::Matrix3f& R_j_i,
                 const Lens& lens, int floor = -1) {
  int seen = 0, left = int(grid.size());
  for (const Eigen::Vector3f& r : grid) {
    if (seen + left <= floor) break;
    const auto uv = lens.project(R_j_i * r);
    seen += uv && lens.inside(*uv);
    --left;
  }
  return seen;
}

/// Cuts frame i's cone `m` (ascending) to o.sampled_partners frames, ascending: the nearer
/// half by relative rotation, then a random half of the rest (seeded by `seed` and i).
void sampleCone(const std::vector<Eigen::Matrix3d>& R_world_cam, std::size_t i,
                const PairOptions& o, std::uint32_t seed, std::vector<std::uint32_t>& m) {
  // trace(R_i^T R_j) = 1 + 2 cos(angle of R_j_i): larger is nearer; ties by frame index.
  std::vector<std::pair<double, std::uint32_t>> by_angle(m.size());
  for (std::size_t k = 0; k < m.size(); ++k)
    by_angle[k] = {-(R_world_cam[i].array() * R_world_cam[m[k]].array()).sum(), m[k]};
  const std::size_t nearest = std::size_t(o.sampled_partners) / 2;
  std::nth_element(by_angle.begin(), by_angle.begin() + std::ptrdiff_t(nearest), by_angle.end());
  std::mt19937 rng(seed ^ std::uint32_t(i * 2654435761u));
  const std::size_t keep = std::size_t(o.sampled_partners);
  for (std::size_t k = nearest; k < keep; ++k)  // a partial Fisher-Yates shuffle of the rest
    std::swap(by_angle[k],
              by_angle[std::uniform_int_distribution<std::size_t>(k, by_angle.size() - 1)(rng)]);
  m.resize(keep);
  for (std::size_t k = 0; k < keep; ++k) m[k] = by_angle[k].second;
  std::sort(m.begin(), m.end());
  m.shrink_to_fit();
}

}  // namespace

std::vector<FramePair> candidatePairs(const std::vector<Eigen::Matrix3d>& R_world_cam,
                                      const Lens& lens, const PairOptions& o, unsigned threads,
                                      std::uint32_t seed, std::vector<bool>& overlapping) {
  UKFPANO_ENSURE(o.sampled_partners >= 2 && o.sampled_partners <= o.max_measured_partners);
  const std::size_t n = R_world_cam.size();
  std::vector<Eigen::Vector3f> grid;
  for (int r = 0; r < kGridRows; ++r)
    for (int c = 0; c < kGridCols; ++c) {
      grid.push_back(lens.rayFloat((c + 0.5f) * lens.width() / kGridCols - 0.5f,
                                   (r + 0.5f) * lens.height() / kGridRows - 0.5f));
    }
  // The widest angle between two rays of one frame bounds the optical-axis angle of any
  // overlapping pair (twice the half-diagonal).
  // (The farthest corner: the principal point need not be central, and a wide lens's corner
  // may lie past 90 deg, where acos still holds.)
  const Eigen::Vector3f axis = lens.rayFloat(lens.camera.cx, lens.camera.cy);
  double max_axis_angle = 0;
  for (const float u : {-0.5f, lens.camera.width - 0.5f})
    for (const float v : {-0.5f, lens.camera.height - 0.5f})
      max_axis_angle =
          std::max(max_axis_angle,
                   2.0 * std::acos(std::clamp(double(axis.dot(lens.rayFloat(u, v))), -1.0, 1.0)));
  // The cone as a dot product; past 180 deg it holds every frame.
  const double min_axis_dot = max_axis_angle >= std::numbers::pi ? -2.0 : std::cos(max_axis_angle);
  const Eigen::Vector3d axis_cam = axis.cast<double>();
  std::vector<Eigen::Vector3d> axes(n);
  for (std::size_t k = 0; k < n; ++k) axes[k] = R_world_cam[k] * axis_cam;

  // measured[i]: the frames whose overlap with frame i is measured, ascending. Without
  // sampling the relation is symmetric.
  std::vector<std::vector<std::uint32_t>> measured(n);
  parallelFor(n, threads, [&](std::size_t i) {
    std::vector<std::uint32_t>& m = measured[i];
    for (std::size_t j = 0; j < n; ++j)
      if (j != i && axes[i].dot(axes[j]) >= min_axis_dot) m.push_back(std::uint32_t(j));
    if (m.size() > std::size_t(o.max_measured_partners)) sampleCone(R_world_cam, i, o, seed, m);
  });

  // Each pair is measured once, in the row of its smaller frame, or in the only row that
  // lists it. Its overlap, the larger of the two directions', is the same seen from either.
  // min_seen: the fewest grid points that make min_overlap (the same test as on the fraction).
  int min_seen = 0;
  while (min_seen <= int(grid.size()) && double(min_seen) / double(grid.size()) < o.min_overlap)
    ++min_seen;
  std::vector<std::vector<std::pair<std::uint32_t, int>>> seen(n);  // (j, grid points)
  parallelFor(n, threads, [&](std::size_t i) {
    for (const std::uint32_t j : measured[i]) {
      if (j < i && std::binary_search(measured[j].begin(), measured[j].end(), std::uint32_t(i)))
        continue;
      const Eigen::Matrix3f R_j_i = (R_world_cam[j].transpose() * R_world_cam[i]).cast<float>();
      const Eigen::Matrix3f R_i_j = R_j_i.transpose();
      // The larger direction's count, when it reaches min_seen: the second direction stops
      // as soon as it cannot exceed both the first and min_seen - 1.
      const int first = overlapCount(grid, R_j_i, lens);
      const int s = std::max(first, overlapCount(grid, R_i_j, lens, std::max(first, min_seen - 1)));
      if (s >= min_seen) seen[i].emplace_back(j, s);
    }
  });
  measured = {};

  // Per frame: (overlap, partner) of every overlapping partner, by partner (rows in order),
  // then by overlap.
  std::vector<std::vector<std::pair<double, std::uint32_t>>> partners(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (const auto& [j, s] : seen[i]) {
      const double f = double(s) / double(grid.size());
      partners[i].emplace_back(f, j);
      partners[j].emplace_back(f, std::uint32_t(i));
    }
    seen[i] = {};
  }
  parallelFor(n, threads, [&](std::size_t i) {
    std::stable_sort(partners[i].begin(), partners[i].end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
  });

  std::vector<FramePair> pairs;
  std::mt19937 rng(seed);
  overlapping.assign(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    auto& p = partners[i];
    overlapping[i] = !p.empty();
    const std::size_t best = std::min<std::size_t>(p.size(), std::size_t(o.best_partners));
    // Random others: a seeded shuffle of the rest, the first random_partners of it.
    std::shuffle(p.begin() + std::ptrdiff_t(best), p.end(), rng);
    const std::size_t take = std::min(p.size(), best + std::size_t(o.random_partners));
    for (std::size_t k = 0; k < take; ++k) {
      const auto a = std::uint32_t(i), b = p[k].second;
      pairs.push_back({std::min(a, b), std::max(a, b), p[k].first});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const FramePair& a, const FramePair& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  pairs.erase(
      std::unique(pairs.begin(), pairs.end(),
                  [](const FramePair& a, const FramePair& b) { return a.i == b.i && a.j == b.j; }),
      pairs.end());
  return pairs;
}

}  // namespace ukfpano::align::detail
