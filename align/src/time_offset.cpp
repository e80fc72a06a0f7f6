#include "ukfpano/align/time_offset.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <optional>
#include <string>

#include "parabolic_minimum.hpp"
#include "text_format.hpp"
#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"
#include "ukfpano/filter/interpolation.hpp"
#include "ukfpano/render/frame_rotations.hpp"

namespace ukfpano::align {
namespace {

using detail::parabolicMinimum;

using render::CameraModel;
using render::cameraRay;
using render::projectToCamera;
using render::toMat3;

constexpr double kCoarseStep = 0.020, kFineStep = 0.002, kFineHalfWidth = 0.030;
constexpr double kUniquenessWindow = 0.1;  ///< "another minimum" lies further away than this
constexpr double kMinConfidence = 0.02;    ///< less: no distinct minimum
/// With TimeOffsetOptions::centre_is_estimate, the offsets this far and twice as far either side
/// of the centre that it must fit better than (s; a multiple of kCoarseStep, beyond
/// kUniquenessWindow).
constexpr double kQuickCheckS = 0.12;
constexpr double kMinOverlap = 0.10;  ///< of the grid; less counts as uncorrelated
constexpr int kGroups = 8;

/// A grey pyramid level of every frame (the digest's), with the camera model scaled to it.
struct Level {
  int w = 0, h = 0;
  CameraModel cam;
  const std::vector<std::vector<float>>* grey = nullptr;  ///< per frame, row-major
  std::vector<glm::vec3> rays;                            ///< camera-frame ray of each pixel centre
};

Level makeLevel(const FrameDigest& frames, const std::vector<std::vector<float>>& grey,
                const CameraModel& cam, int factor) {
  Level L;
  L.w = frames.width / factor;
  L.h = frames.height / factor;
  L.cam = cam;
  L.cam.width = L.w;
  L.cam.height = L.h;
  L.cam.fx = cam.fx / float(factor);
  L.cam.fy = cam.fy / float(factor);
  L.cam.cx = (cam.cx + 0.5f) / float(factor) - 0.5f;
  L.cam.cy = (cam.cy + 0.5f) / float(factor) - 0.5f;
  L.grey = &grey;
  for (int y = 0; y < L.h; ++y)
    for (int x = 0; x < L.w; ++x) L.rays.push_back(cameraRay(L.cam, float(x), float(y)));
  return L;
}

float sampleGrey(const std::vector<float>& g, int w, int h, float u, float v) {
  const int x0 = std::min(int(u), w - 2), y0 = std::min(int(v), h - 2);
  const float tx = u - float(x0), ty = v - float(y0);
  const float* r0 = g.data() + std::size_t(y0) * w + x0;
  const float* r1 = r0 + w;
  return (r0[0] * (1 - tx) + r0[1] * tx) * (1 - ty) + (r1[0] * (1 - tx) + r1[1] * tx) * ty;
}

/// 1 - NCC of frame i against frame j warped into it; 1 when they barely overlap or the
/// overlap has no texture.
float pairCost(const Level& L, std::size_t i, std::size_t j, const glm::mat3& R_j_i) {
  double n = 0, sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  const std::vector<float>& gi = (*L.grey)[i];
  const std::vector<float>& gj = (*L.grey)[j];
  for (std::size_t p = 0; p < L.rays.size(); ++p) {
    const auto uv = projectToCamera(L.cam, R_j_i * L.rays[p]);
    if (!uv ||
        !(uv->x >= 0.0f && uv->y >= 0.0f && uv->x <= float(L.w - 1) && uv->y <= float(L.h - 1)))
      continue;
    const double a = gi[p], b = sampleGrey(gj, L.w, L.h, uv->x, uv->y);
    n += 1;
    sa += a;
    sb += b;
    saa += a * a;
    sbb += b * b;
    sab += a * b;
  }
  if (n < kMinOverlap * double(L.rays.size())) return 1.0f;
  const double va = saa - sa * sa / n, vb = sbb - sb * sb / n, cov = sab - sa * sb / n;
  if (va < 1e-3 * n || vb < 1e-3 * n) return 1.0f;
  return float(1.0 - cov / std::sqrt(va * vb));
}

using detail::fixed;

struct Pair {
  std::uint32_t i, j;
};

class Problem {
 public:
  Problem(const FrameDigest& f, const RotationLog& log, const TimeOffsetOptions& o)
      : frames_(f), log_(log), o_(o) {}

  /// Per-pair costs at offset d on level L.
  std::vector<float> costs(const Level& L, const std::vector<Pair>& pairs, double d) {
    ++evaluations;
    std::vector<std::optional<glm::mat3>> R(frames_.count());
    for (std::size_t k = 0; k < frames_.count(); ++k)
      if (auto q = interpolateRotation(log_, frames_.ts[k] - d, o_.max_gap_s)) R[k] = toMat3(*q);
    std::vector<float> c(pairs.size(), 1.0f);
    parallelFor(pairs.size(), o_.threads, [&](std::size_t p) {
      const auto& Ri = R[pairs[p].i];
      const auto& Rj = R[pairs[p].j];
      if (Ri && Rj) c[p] = pairCost(L, pairs[p].i, pairs[p].j, glm::transpose(*Rj) * *Ri);
    });
    return c;
  }
  std::size_t evaluations = 0;

 private:
  const FrameDigest& frames_;
  const RotationLog& log_;
  const TimeOffsetOptions& o_;
};

double mean(const std::vector<float>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / double(std::max<std::size_t>(1, v.size()));
}

std::vector<Pair> choosePairs(const FrameDigest& frames, const RotationLog& log,
                              const TimeOffsetOptions& o, double centre) {
  // Only frames with a rotation at every candidate offset: a pair that lost a frame at some
  // offsets would make the cost reward offsets that keep frames inside the log.
  std::vector<std::optional<glm::vec3>> axis(frames.count());
  const int steps = int(std::floor(2 * (o.search_s + kFineHalfWidth) / kFineStep + 1e-9));
  for (std::size_t k = 0; k < frames.count(); ++k) {
    bool usable = true;
    for (int i = 0; i <= steps && usable; i += 5)  // every 10 ms: finer than any gap bound
      usable =
          interpolateRotation(
              log, frames.ts[k] - centre + o.search_s + kFineHalfWidth - i * kFineStep, o.max_gap_s)
              .has_value();
    if (!usable) continue;
    if (auto q = interpolateRotation(log, frames.ts[k] - centre, o.max_gap_s))
      axis[k] = toMat3(*q) * glm::vec3(1, 0, 0);
  }
  const float cos_max = std::cos(glm::radians(float(o.max_pair_angle_deg)));
  std::vector<Pair> all;
  for (std::uint32_t i = 0; i < frames.count(); ++i)
    for (std::uint32_t j = i + 1; j < frames.count(); ++j)
      if (axis[i] && axis[j] && frames.ts[j] - frames.ts[i] >= o.min_pair_dt_s &&
          glm::dot(*axis[i], *axis[j]) >= cos_max)
        all.push_back({i, j});
  if (all.size() <= o.max_pairs) return all;
  std::vector<Pair> chosen;  // evenly spread, deterministic
  for (std::size_t k = 0; k < o.max_pairs; ++k) chosen.push_back(all[k * all.size() / o.max_pairs]);
  return chosen;
}

}  // namespace

Result<TimeOffset> estimateTimeOffset(const FrameStack& frames, const CameraModel& camera,
                                      const RotationLog& rotations, const TimeOffsetOptions& o) {
  return estimateTimeOffset(
      digestFrames(frames, {.time_offset_levels = true, .features = {}, .threads = o.threads}),
      camera, rotations, o);
}

Result<TimeOffset> estimateTimeOffset(const FrameDigest& frames, const CameraModel& camera,
                                      const RotationLog& rotations, const TimeOffsetOptions& o) {
  UKFPANO_ENSURE(frames.hasLevels());
  TimeOffset r;
  const double centre = kCoarseStep * std::round(o.centre_s / kCoarseStep);
  const std::vector<Pair> pairs = choosePairs(frames, rotations, o, centre);
  r.pairs = pairs.size();
  if (pairs.size() < 8)
    return Failure{"only " + std::to_string(pairs.size()) +
                   " overlapping frame pairs at least 0.25 s apart with rotations over the whole "
                   "search range (need 8): too few frames, or a rotation log that does not reach "
                   "the search range beyond them"};
  Problem problem(frames, rotations, o);
  const Level coarse = makeLevel(frames, frames.grey_coarse, camera, FrameDigest::kCoarseFactor);
  const Level fine = makeLevel(frames, frames.grey_fine, camera, FrameDigest::kFineFactor);

  const int n_coarse = int(std::floor(2 * o.search_s / kCoarseStep + 1e-9)) + 1;
  std::vector<double> coarse_cost(static_cast<std::size_t>(n_coarse), -1.0);
  const double first = centre - o.search_s;
  const auto coarseAt = [&](int k) {
    double& c = coarse_cost[std::size_t(k)];
    if (c < 0) c = mean(problem.costs(coarse, pairs, first + k * kCoarseStep));
    return c;
  };
  if (o.centre_is_estimate) {
    // The centre should be near the minimum: refuse at once when it fits no better than offsets
    // kQuickCheckS and twice that away (the confidence of any minimum there would be as low).
    const int mid = n_coarse / 2, step = int(std::lround(kQuickCheckS / kCoarseStep));
    double away = 1e9;
    for (int k : {mid - 2 * step, mid - step, mid + step, mid + 2 * step})
      if (k >= 0 && k < n_coarse) away = std::min(away, coarseAt(k));
    const double quick = away < 1e9 ? 1.0 - coarseAt(mid) / away : 1.0;
    if (quick < kMinConfidence)
      return Failure{"the motion does not constrain the offset (the cost at " + fixed(centre, 3) +
                     " s is no lower than " + fixed(kQuickCheckS, 2) + " and " +
                     fixed(2 * kQuickCheckS, 2) + " s from it: confidence " +
                     fixed(std::max(quick, 0.0), 3) + ")"};
  }
  for (int k = 0; k < n_coarse; ++k) coarseAt(k);
  const std::size_t best =
      std::size_t(std::min_element(coarse_cost.begin(), coarse_cost.end()) - coarse_cost.begin());
  const double best_coarse = first + double(best) * kCoarseStep;
  double other = 1e9;
  for (int k = 0; k < n_coarse; ++k)
    if (std::abs(first + k * kCoarseStep - best_coarse) > kUniquenessWindow)
      other = std::min(other, coarse_cost[std::size_t(k)]);
  r.confidence = other < 1e9 ? std::clamp(1.0 - coarse_cost[best] / other, 0.0, 1.0) : 0.0;
  // Refused on the coarse pass alone: the fine pass (the larger level) would not change these.
  if (r.confidence < kMinConfidence)
    return Failure{"the motion does not constrain the offset (no distinct minimum, confidence " +
                   std::to_string(r.confidence) + ")"};
  if (best == 0 || best + 1 == coarse_cost.size())
    return Failure{"the best offset lies at the edge of the search range (" +
                   std::to_string(first) + " to " + std::to_string(centre + o.search_s) +
                   " s): widen it with --search"};

  // Fine search around the coarse minimum; per-pair costs kept for the group estimates.
  const int n_fine = int(std::lround(2 * kFineHalfWidth / kFineStep)) + 1;
  const double x0 = best_coarse - kFineHalfWidth;
  std::vector<std::vector<float>> per_pair(static_cast<std::size_t>(n_fine));
  std::vector<double> fine_cost(static_cast<std::size_t>(n_fine));
  for (int k = 0; k < n_fine; ++k) {
    per_pair[std::size_t(k)] = problem.costs(fine, pairs, x0 + k * kFineStep);
    fine_cost[std::size_t(k)] = mean(per_pair[std::size_t(k)]);
  }
  r.offset_s = parabolicMinimum(fine_cost, x0, kFineStep);
  std::vector<double> group_estimates;
  for (int g = 0; g < kGroups; ++g) {
    std::vector<double> y(static_cast<std::size_t>(n_fine), 0.0);
    for (int k = 0; k < n_fine; ++k)
      for (std::size_t p = std::size_t(g); p < pairs.size(); p += kGroups)
        y[std::size_t(k)] += per_pair[std::size_t(k)][p];
    group_estimates.push_back(parabolicMinimum(y, x0, kFineStep));
  }
  const double gm = std::accumulate(group_estimates.begin(), group_estimates.end(), 0.0) / kGroups;
  double var = 0;
  for (double e : group_estimates) var += (e - gm) * (e - gm);
  r.uncertainty_s = std::sqrt(var / (kGroups - 1)) / std::sqrt(double(kGroups));
  r.evaluations = problem.evaluations;

  if (r.uncertainty_s > 0.05)
    return Failure{"the estimate is too uncertain (" + std::to_string(r.uncertainty_s) + " s)"};
  return r;
}

}  // namespace ukfpano::align
