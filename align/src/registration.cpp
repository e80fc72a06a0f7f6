#include "ukfpano/align/registration.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <mutex>
#include <numeric>

#include "features.hpp"
#include "frame_pairs.hpp"
#include "rotation_solve.hpp"
#include "ukfpano/align/detail/rotation_ransac.hpp"
#include "ukfpano/core/parallel.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/filter/interpolation.hpp"

namespace ukfpano::align {

std::optional<FeatureKind> parseFeatureKind(const std::string& s) {
  if (s == "orb") return FeatureKind::kOrb;
  if (s == "akaze") return FeatureKind::kAkaze;
  if (s == "sift") return FeatureKind::kSift;
  return std::nullopt;
}

const char* toString(FeatureKind f) {
  switch (f) {
    case FeatureKind::kOrb:
      return "orb";
    case FeatureKind::kAkaze:
      return "akaze";
    case FeatureKind::kSift:
      return "sift";
  }
  return "?";
}

const char* toString(UnlinkedReason r) {
  switch (r) {
    case UnlinkedReason::kNoOverlap:
      return "no overlapping frame by the prior";
    case UnlinkedReason::kNoFeatures:
      return "too few features (texture)";
    case UnlinkedReason::kNoVerifiedPair:
      return "no pair verified";
    case UnlinkedReason::kRotationInconsistent:
      return "matches fit no rotation";
  }
  return "?";
}

std::string RegistrationReport::summary() const {
  if (frames_linked == 0)
    return "no frame linked to another (" + std::to_string(pairs_tried) +
           " pairs tried): every rotation left on the prior";
  char line[320];
  std::snprintf(line, sizeof line,
                "%zu of %zu frames linked, %zu of %zu pairs verified (%zu fit no rotation, %zu "
                "contradict the prior, %zu rejected by the solve), %zu matches, residual RMS "
                "%.2f -> %.2f px, corrections mean %.3f max %.3f deg",
                frames_linked, frames, pairs_verified, pairs_tried, pairs_inconsistent,
                pairs_contradicting_prior, pairs_rejected_by_solve, matches_used,
                residual_rms_px_before, residual_rms_px_after, mean_correction_deg,
                max_correction_deg);
  return line;
}

namespace {

using detail::FramePair;
using detail::Rays;

enum class PairOutcome {
  kFewMatches,
  kInconsistent,
  kContradictsPrior,
  kVerified,
  kRejectedBySolve
};

struct PairResult {
  PairOutcome outcome = PairOutcome::kFewMatches;
  std::size_t matches = 0;
  Rays a, b;                   ///< the inliers kept for the solve (camera frames i and j)
  std::vector<double> weight;  ///< of each kept inlier
};

constexpr double kRad = 3.14159265358979323846 / 180.0;
constexpr int kSpreadCells = 4;  ///< inliers spread over a kSpreadCells^2 grid of frame i
/// "Many matches": a pair with this many times min_inliers ratio-test matches that fits no
/// rotation is evidence of parallax or motion, not of missing overlap.
constexpr int kManyMatchesFactor = 2;
/// Solve-and-reject rounds, and the rejection bound in medians of the pairs' residual RMS.
constexpr int kRejectionRounds = 2;
constexpr double kRejectionMedians = 3.0;

Eigen::Vector3d ray(const render::CameraModel& camera, cv::Point2f p) {
  const glm::vec3 r = render::cameraRay(camera, p.x, p.y);
  return Eigen::Vector3d(r.x, r.y, r.z).normalized();
}

/// At most `keep` of the inliers, taken round-robin from the cells of a grid over frame i.
std::vector<int> spreadOver(const std::vector<int>& inliers, const std::vector<cv::Point2f>& px,
                            const render::CameraModel& camera, std::size_t keep) {
  if (inliers.size() <= keep) return inliers;
  std::array<std::vector<int>, kSpreadCells * kSpreadCells> cells;
  for (int k : inliers) {
    const cv::Point2f p = px[std::size_t(k)];
    const int cx = std::clamp(int(p.x * kSpreadCells / camera.width), 0, kSpreadCells - 1);
    const int cy = std::clamp(int(p.y * kSpreadCells / camera.height), 0, kSpreadCells - 1);
    cells[std::size_t(cy * kSpreadCells + cx)].push_back(k);
  }
  std::vector<int> out;
  for (std::size_t round = 0; out.size() < keep; ++round)
    for (const auto& c : cells)
      if (round < c.size() && out.size() < keep) out.push_back(c[round]);
  return out;
}

PairResult verifyPair(const detail::FrameFeatures& fi, const detail::FrameFeatures& fj,
                      const std::vector<std::pair<int, int>>& matches,
                      const Eigen::Matrix3d& R_j_i_prior, const render::CameraModel& camera,
                      const RegistrationOptions& o, std::uint32_t seed) {
  PairResult r;
  r.matches = matches.size();
  if (int(matches.size()) < o.min_inliers) return r;
  Rays a, b;
  std::vector<cv::Point2f> px_i;
  std::vector<double> weight;
  for (const auto& [qi, qj] : matches) {
    a.push_back(ray(camera, fi.px[std::size_t(qi)]));
    b.push_back(ray(camera, fj.px[std::size_t(qj)]));
    px_i.push_back(fi.px[std::size_t(qi)]);
    weight.push_back(o.weight_by_scale
                         ? 1.0 / std::max(fi.scale[std::size_t(qi)], fj.scale[std::size_t(qj)])
                         : 1.0);
  }
  const bool many = int(matches.size()) >= kManyMatchesFactor * o.min_inliers;
  const auto fit = detail::fitRotationRansac(a, b, o.ransac_threshold_px / double(camera.fx),
                                             o.ransac_hypotheses, seed);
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
  for (int k : spreadOver(fit->inliers, px_i, camera, std::size_t(o.max_matches_per_pair))) {
    r.a.push_back(a[std::size_t(k)]);
    r.b.push_back(b[std::size_t(k)]);
    r.weight.push_back(weight[std::size_t(k)]);
  }
  return r;
}

/// Progress from worker threads: one callback at a time, in increasing `done`.
class StageProgress {
 public:
  StageProgress(const RegistrationOptions& o, const char* stage, std::size_t total)
      : o_(o), stage_(stage), total_(total) {}
  void step() {
    if (!o_.progress) return;
    std::lock_guard lock(m_);
    o_.progress(stage_, ++done_, total_);
  }

 private:
  const RegistrationOptions& o_;
  const char* stage_;
  std::size_t total_, done_ = 0;
  std::mutex m_;
};

/// The spans of time-consecutive frames whose pairs with many matches mostly fit no rotation.
std::vector<InconsistentSpan> inconsistentSpans(const std::vector<double>& t,
                                                const std::vector<std::size_t>& index,
                                                const std::vector<int>& inconsistent,
                                                const std::vector<int>& conclusive) {
  std::vector<InconsistentSpan> spans;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!(conclusive[k] > 0 && 2 * inconsistent[k] > conclusive[k])) continue;
    if (!spans.empty() && spans.back().first_frame + spans.back().frames == index[k]) {
      spans.back().t_end = t[k];
      ++spans.back().frames;
    } else {
      spans.push_back({t[k], t[k], index[k], 1});
    }
  }
  return spans;
}

bool faultBetween(const std::vector<FaultInterval>& faults, double t0, double t1) {
  return std::any_of(faults.begin(), faults.end(), [&](const FaultInterval& f) {
    return f.source == "imu" && f.channel.size() == 2 && f.channel[0] == 'w' && f.t_start <= t1 &&
           f.t_end >= t0;
  });
}

}  // namespace

Result<Registration> refineRotations(const FrameStack& frames, const render::CameraModel& camera,
                                     const RotationLog& prior, double time_offset_s,
                                     const std::vector<FaultInterval>& gyro_faults,
                                     const RegistrationOptions& o) {
  if (camera.width != frames.width || camera.height != frames.height)
    return Failure{"the camera model is for " + std::to_string(camera.width) + " x " +
                   std::to_string(camera.height) + " frames but the frames are " +
                   std::to_string(frames.width) + " x " + std::to_string(frames.height)};
  Registration out;
  RegistrationReport& rep = out.report;
  const unsigned threads =
      o.threads ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  Stopwatch watch;

  // The prior at each frame's capture time; frames outside it take no part.
  std::vector<Quat> q0;
  std::vector<std::size_t> order(frames.count());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return frames.ts[a] < frames.ts[b]; });
  for (std::size_t k : order) {
    const double t = frames.ts[k] - time_offset_s;
    const auto q = interpolateRotation(prior, t, o.max_gap_s);
    if (!q) {
      ++rep.frames_outside_prior;
      continue;
    }
    out.frame_index.push_back(k);
    out.frame_times.push_back(t);
    q0.push_back(q->normalized());
  }
  const std::size_t n = q0.size();
  rep.frames = n;
  if (n < 2)
    return Failure{"the prior rotations cover " + std::to_string(n) + " of " +
                   std::to_string(frames.count()) +
                   " frames (check the time offset and that the rotations are of this recording)"};
  std::vector<Eigen::Matrix3d> R0(n);
  for (std::size_t k = 0; k < n; ++k) R0[k] = q0[k].toRotationMatrix();

  std::vector<bool> overlapping;
  const std::vector<FramePair> pairs = detail::candidatePairs(R0, camera, o, overlapping);
  rep.pairs_tried = pairs.size();
  rep.stages.pairs_s = watch.seconds();

  watch.restart();
  std::vector<detail::FrameFeatures> features(n);
  {
    StageProgress progress(o, "detect", n);
    parallelFor(n, threads, [&](std::size_t k) {
      if (overlapping[k])
        features[k] = detail::detectFeatures(frames.frame(out.frame_index[k]), frames.width,
                                             frames.height, o);
      progress.step();
    });
  }
  std::size_t feature_total = 0;
  for (const auto& f : features) feature_total += f.px.size();
  rep.mean_features = feature_total / n;
  rep.stages.detect_s = watch.seconds();

  watch.restart();
  // Matching in two windows: first where a keypoint lies if the prior is nearly right (most
  // pairs), then, for the pairs that did not verify, where it may lie if the prior is off by
  // as much as the gate (a stuck gyro, far partners).
  std::vector<PairResult> results(pairs.size());
  std::vector<std::size_t> todo(pairs.size());
  std::iota(todo.begin(), todo.end(), 0);
  const double narrow_deg = std::min(o.narrow_window_deg, o.max_prior_disagreement_deg);
  for (const double window_deg : {narrow_deg, o.max_prior_disagreement_deg}) {
    const float radius_px = float(camera.fx * std::tan(std::min(window_deg, 60.0) * kRad));
    watch.restart();
    std::vector<std::vector<std::pair<int, int>>> matches(todo.size());
    {
      StageProgress progress(o, "match", todo.size());
      parallelFor(todo.size(), threads, [&](std::size_t t) {
        const FramePair& fp = pairs[todo[t]];
        const detail::FrameFeatures& fi = features[fp.i];
        const Eigen::Matrix3f R_j_i = (R0[fp.j].transpose() * R0[fp.i]).cast<float>();
        std::vector<std::optional<cv::Point2f>> predicted(fi.size());
        for (std::size_t k = 0; k < fi.size(); ++k) {
          const glm::vec3 r = render::cameraRay(camera, fi.px[k].x, fi.px[k].y);
          const Eigen::Vector3f d = R_j_i * Eigen::Vector3f(r.x, r.y, r.z);
          if (const auto uv = render::projectToCamera(camera, glm::vec3(d.x(), d.y(), d.z())))
            predicted[k] = cv::Point2f(uv->x, uv->y);
        }
        matches[t] = detail::matchFeatures(fi, features[fp.j], predicted, radius_px, o.ratio);
        progress.step();
      });
    }
    rep.stages.match_s += watch.seconds();
    watch.restart();
    parallelFor(todo.size(), threads, [&](std::size_t t) {
      const std::size_t p = todo[t];
      const FramePair& fp = pairs[p];
      results[p] =
          verifyPair(features[fp.i], features[fp.j], matches[t], R0[fp.j].transpose() * R0[fp.i],
                     camera, o, o.seed * 2654435761u + std::uint32_t(p));
    });
    rep.stages.verify_s += watch.seconds();
    std::erase_if(todo,
                  [&](std::size_t p) { return results[p].outcome == PairOutcome::kVerified; });
    if (window_deg == o.max_prior_disagreement_deg || todo.empty()) break;
  }

  watch.restart();
  detail::SolveInput in;
  in.frames = n;
  in.focal_px = camera.fx;
  in.ray_huber_px = o.ray_huber_px;
  in.relative_huber_sigmas = o.relative_huber_sigmas;
  in.absolute_sigma_rad = o.absolute_sigma_deg * kRad;
  in.max_iterations = o.max_iterations;
  in.threads = threads;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double dt = out.frame_times[k + 1] - out.frame_times[k];
    if (dt > o.max_prior_gap_s) continue;
    if (faultBetween(gyro_faults, out.frame_times[k], out.frame_times[k + 1])) {
      rep.frames_in_gyro_faults.push_back(out.frame_index[k + 1]);
      continue;
    }
    const double sigma = o.relative_sigma_deg * kRad * std::sqrt(std::max(dt, 1e-3) / 0.1);
    in.relative.push_back({std::uint32_t(k), std::uint32_t(k + 1), sigma});
  }
  // Solve; then drop the pairs the solution does not explain (a repeated texture can verify a
  // wrong rotation: all its matches agree with each other, not with the other pairs) and solve
  // again.
  if (o.progress) o.progress("solve", 0, 1);
  Result<detail::SolveOutput> solved = Failure{""};
  std::vector<std::size_t> pair_of_match;
  for (int round = 0;; ++round) {
    in.matches.clear();
    pair_of_match.clear();
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      if (results[p].outcome != PairOutcome::kVerified) continue;
      const FramePair& fp = pairs[p];
      const PairResult& r = results[p];
      for (std::size_t k = 0; k < r.a.size(); ++k) {
        in.matches.push_back({fp.i, fp.j, R0[fp.i] * r.a[k], R0[fp.j] * r.b[k], r.weight[k]});
        pair_of_match.push_back(p);
      }
    }
    solved = detail::solveCorrections(in);
    if (!solved) return Failure{solved.reason()};
    if (round == kRejectionRounds) break;
    std::vector<double> sum(pairs.size(), 0.0);
    std::vector<int> count(pairs.size(), 0);
    for (std::size_t m = 0; m < in.matches.size(); ++m) {
      const detail::RayMatch& x = in.matches[m];
      const Vec3 d = expMap(solved->d[x.i]) * x.u - expMap(solved->d[x.j]) * x.v;
      sum[pair_of_match[m]] += d.squaredNorm() * camera.fx * camera.fx;
      ++count[pair_of_match[m]];
    }
    std::vector<double> rms;
    for (std::size_t p = 0; p < pairs.size(); ++p)
      if (count[p]) rms.push_back(std::sqrt(sum[p] / count[p]));
    if (rms.empty()) break;
    std::nth_element(rms.begin(), rms.begin() + std::ptrdiff_t(rms.size() / 2), rms.end());
    const double limit = std::max(o.pair_rejection_px, kRejectionMedians * rms[rms.size() / 2]);
    std::size_t rejected = 0;
    for (std::size_t p = 0; p < pairs.size(); ++p)
      if (count[p] && std::sqrt(sum[p] / count[p]) > limit) {
        results[p].outcome = PairOutcome::kRejectedBySolve;
        ++rejected;
      }
    if (rejected == 0) break;
  }
  if (o.progress) o.progress("solve", 1, 1);
  rep.stages.solve_s = watch.seconds();
  rep.matches_used = in.matches.size();
  std::vector<int> verified(n, 0), inconsistent(n, 0), conclusive(n, 0);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const FramePair& fp = pairs[p];
    const PairOutcome outcome = results[p].outcome;
    for (std::uint32_t f : {fp.i, fp.j}) {
      verified[f] += outcome == PairOutcome::kVerified;
      inconsistent[f] += outcome == PairOutcome::kInconsistent;
      conclusive[f] += outcome != PairOutcome::kFewMatches;
    }
    rep.pairs_verified += outcome == PairOutcome::kVerified;
    rep.pairs_inconsistent += outcome == PairOutcome::kInconsistent;
    rep.pairs_contradicting_prior += outcome == PairOutcome::kContradictsPrior;
    rep.pairs_rejected_by_solve += outcome == PairOutcome::kRejectedBySolve;
  }
  rep.residual_rms_px_before = solved->rms_px_before;
  rep.residual_rms_px_after = solved->rms_px_after;
  rep.solver_iterations = solved->iterations;
  rep.solver_converged = solved->converged;

  for (std::size_t k = 0; k < n; ++k) {
    if (verified[k] > 0) {
      ++rep.frames_linked;
      continue;
    }
    const UnlinkedReason why = !overlapping[k] ? UnlinkedReason::kNoOverlap
                               : int(features[k].px.size()) < o.min_inliers
                                   ? UnlinkedReason::kNoFeatures
                               : inconsistent[k] > 0 ? UnlinkedReason::kRotationInconsistent
                                                     : UnlinkedReason::kNoVerifiedPair;
    rep.unlinked.push_back({out.frame_index[k], why});
  }
  rep.inconsistent_spans =
      inconsistentSpans(out.frame_times, out.frame_index, inconsistent, conclusive);

  // Corrections, then the dense log: the correction slerped between frame times.
  std::vector<Quat> c(n);
  double sum_deg = 0;
  for (std::size_t k = 0; k < n; ++k) {
    c[k] = expMap(solved->d[k]);
    const double deg = solved->d[k].norm() / kRad;
    sum_deg += deg;
    rep.max_correction_deg = std::max(rep.max_correction_deg, deg);
    out.q_world_cam.push_back((c[k] * q0[k]).normalized());
  }
  rep.mean_correction_deg = sum_deg / double(n);
  out.rotations = prior;
  for (std::size_t s = 0; s < prior.size(); ++s) {
    const double t = prior.t[s];
    const auto hi = std::upper_bound(out.frame_times.begin(), out.frame_times.end(), t);
    Quat corr;
    if (hi == out.frame_times.begin()) {
      corr = c.front();
    } else if (hi == out.frame_times.end()) {
      corr = c.back();
    } else {
      const std::size_t b = std::size_t(hi - out.frame_times.begin()), a = b - 1;
      const double u = (t - out.frame_times[a]) / (out.frame_times[b] - out.frame_times[a]);
      corr = slerp(c[a], c[b], u);
    }
    out.rotations.q_world_body[s] = (corr * prior.q_world_body[s]).normalized();
  }
  return out;
}

}  // namespace ukfpano::align
