#include "pair_links.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "stage_progress.hpp"
#include "text_format.hpp"
#include "ukfpano/core/parallel.hpp"
#include "ukfpano/core/stopwatch.hpp"

namespace ukfpano::align::detail {
namespace {

using detail::kRad;
constexpr int kSpreadCells = 4;  ///< inliers spread over a kSpreadCells^2 grid of frame i
/// "Many matches": a pair with this many times min_inliers ratio-test matches that fits no
/// rotation is evidence of parallax or motion, not of missing overlap.
constexpr int kManyMatchesFactor = 2;

/// At most `keep` of the inliers, taken round-robin from the cells of a grid over frame i.
std::vector<int> spreadOver(const std::vector<int>& inliers, const std::vector<cv::Point2f>& px,
                            const Lens& lens, std::size_t keep) {
  if (inliers.size() <= keep) return inliers;
  std::array<std::vector<int>, kSpreadCells * kSpreadCells> cells;
  for (int k : inliers) {
    const cv::Point2f p = px[std::size_t(k)];
    const int cx = std::clamp(int(p.x * kSpreadCells / lens.width()), 0, kSpreadCells - 1);
    const int cy = std::clamp(int(p.y * kSpreadCells / lens.height()), 0, kSpreadCells - 1);
    cells[std::size_t(cy * kSpreadCells + cx)].push_back(k);
  }
  std::vector<int> out;
  for (std::size_t round = 0; out.size() < keep; ++round)
    for (const auto& c : cells)
      if (round < c.size() && out.size() < keep) out.push_back(c[round]);
  return out;
}

/// Where the prior puts each keypoint of frame i in frame j (nullopt: behind the camera).
std::vector<std::optional<cv::Point2f>> predict(const FrameFeatures& fi,
                                                const Eigen::Matrix3d& R_j_i, const Lens& lens) {
  const Eigen::Matrix3f R = R_j_i.cast<float>();
  std::vector<std::optional<cv::Point2f>> predicted(fi.size());
  for (std::size_t k = 0; k < fi.size(); ++k) {
    if (const auto uv = lens.project(R * lens.rayFloat(fi.px[k].x, fi.px[k].y)))
      predicted[k] = cv::Point2f(uv->x, uv->y);
  }
  return predicted;
}

PairLink verify(const FrameFeatures& fi, const FrameFeatures& fj,
                const std::vector<std::pair<int, int>>& matches, const Eigen::Matrix3d& R_j_i_prior,
                const Lens& lens, const RegistrationOptions& o, std::uint32_t seed) {
  PairLink r;
  r.matches = matches.size();
  if (int(matches.size()) < o.min_inliers) return r;
  Rays a, b;
  std::vector<cv::Point2f> px_i, px_j;
  std::vector<double> weight;
  for (const auto& [qi, qj] : matches) {
    a.push_back(lens.ray(fi.px[std::size_t(qi)].x, fi.px[std::size_t(qi)].y));
    b.push_back(lens.ray(fj.px[std::size_t(qj)].x, fj.px[std::size_t(qj)].y));
    px_i.push_back(fi.px[std::size_t(qi)]);
    px_j.push_back(fj.px[std::size_t(qj)]);
    weight.push_back(o.weight_by_scale
                         ? 1.0 / std::max(fi.scale[std::size_t(qi)], fj.scale[std::size_t(qj)])
                         : 1.0);
  }
  const bool many = int(matches.size()) >= kManyMatchesFactor * o.min_inliers;
  const auto fit =
      fitRotationRansac(a, b, o.ransac_threshold_px / lens.focalPx(), o.ransac_hypotheses, seed);
  const std::size_t inliers = fit ? fit->inliers.size() : 0;
  if (int(inliers) < o.min_inliers ||
      double(inliers) < o.min_inlier_ratio * double(matches.size())) {
    r.outcome = many ? PairOutcome::kInconsistent : PairOutcome::kFewMatches;
    return r;
  }
  const double disagreement = Eigen::AngleAxisd(fit->R_j_i * R_j_i_prior.transpose()).angle();
  if (disagreement > o.max_prior_disagreement_deg * kRad) {
    r.outcome = PairOutcome::kContradictsPrior;
    return r;
  }
  r.outcome = PairOutcome::kVerified;
  for (int k : spreadOver(fit->inliers, px_i, lens, std::size_t(o.max_matches_per_pair))) {
    r.a.push_back(a[std::size_t(k)]);
    r.b.push_back(b[std::size_t(k)]);
    r.px_a.push_back(px_i[std::size_t(k)]);
    r.px_b.push_back(px_j[std::size_t(k)]);
    r.weight.push_back(weight[std::size_t(k)]);
  }
  return r;
}

}  // namespace

std::vector<PairLink> linkPairs(const std::vector<FrameFeatures>& features,
                                const std::vector<FramePair>& pairs,
                                const std::vector<Eigen::Matrix3d>& R_world_cam, const Lens& lens,
                                const RegistrationOptions& o, unsigned threads, LinkTimes& times) {
  std::vector<PairLink> links(pairs.size());
  std::vector<std::size_t> todo(pairs.size());
  std::iota(todo.begin(), todo.end(), 0);
  auto R_j_i = [&](const FramePair& p) -> Eigen::Matrix3d {
    return R_world_cam[p.j].transpose() * R_world_cam[p.i];
  };
  const double narrow_deg = std::min(o.narrow_window_deg, o.max_prior_disagreement_deg);
  for (const double window_deg : {narrow_deg, o.max_prior_disagreement_deg}) {
    const float radius_px = float(lens.focalPx() * std::tan(std::min(window_deg, 60.0) * kRad));
    Stopwatch watch;
    std::vector<std::vector<std::pair<int, int>>> matches(todo.size());
    {
      StageProgress progress(o, "match", todo.size());
      parallelFor(todo.size(), threads, [&](std::size_t t) {
        const FramePair& fp = pairs[todo[t]];
        matches[t] = matchFeatures(features[fp.i], features[fp.j],
                                   predict(features[fp.i], R_j_i(fp), lens), radius_px, o.ratio);
        progress.step();
      });
    }
    times.match_s += watch.seconds();
    watch.restart();
    parallelFor(todo.size(), threads, [&](std::size_t t) {
      const std::size_t p = todo[t];
      const FramePair& fp = pairs[p];
      links[p] = verify(features[fp.i], features[fp.j], matches[t], R_j_i(fp), lens, o,
                        o.seed * 2654435761u + std::uint32_t(p));
    });
    times.verify_s += watch.seconds();
    std::erase_if(todo, [&](std::size_t p) { return links[p].outcome == PairOutcome::kVerified; });
    if (window_deg == o.max_prior_disagreement_deg || todo.empty()) break;
  }
  return links;
}

}  // namespace ukfpano::align::detail
