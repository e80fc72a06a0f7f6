#include "ukfpano/align/registration.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <thread>

#include "features.hpp"
#include "frame_pairs.hpp"
#include "pair_links.hpp"
#include "rotation_solve.hpp"
#include "stage_progress.hpp"
#include "ukfpano/core/parallel.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/filter/interpolation.hpp"

namespace ukfpano::align {
namespace {

using detail::FramePair;
using detail::PairLink;
using detail::PairOutcome;

constexpr double kRad = 3.14159265358979323846 / 180.0;
/// Solve-and-reject rounds, and the rejection bound in medians of the pairs' residual RMS.
constexpr int kRejectionRounds = 2;
constexpr double kRejectionMedians = 3.0;
/// The relative prior's sigma is relative_sigma_deg per sqrt of this frame spacing.
constexpr double kRelativeSigmaSpacingS = 0.1;

bool gyroFaultBetween(const std::vector<FaultInterval>& faults, double t0, double t1) {
  return std::any_of(faults.begin(), faults.end(), [&](const FaultInterval& f) {
    return f.source == "imu" && f.channel.size() == 2 && f.channel[0] == 'w' && f.t_start <= t1 &&
           f.t_end >= t0;
  });
}

/// Relative priors between time-consecutive frames; the frames after a gyro fault or a long
/// gap get none (and are listed when it was a fault).
std::vector<detail::RelativePrior> relativePriors(const std::vector<double>& t,
                                                  const std::vector<std::size_t>& index,
                                                  const std::vector<FaultInterval>& gyro_faults,
                                                  const RegistrationOptions& o,
                                                  std::vector<std::size_t>& without_prior) {
  std::vector<detail::RelativePrior> priors;
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    const double dt = t[k + 1] - t[k];
    if (dt > o.max_prior_gap_s) continue;
    if (gyroFaultBetween(gyro_faults, t[k], t[k + 1])) {
      without_prior.push_back(index[k + 1]);
      continue;
    }
    const double sigma =
        o.relative_sigma_deg * kRad * std::sqrt(std::max(dt, 1e-3) / kRelativeSigmaSpacingS);
    priors.push_back({std::uint32_t(k), std::uint32_t(k + 1), sigma});
  }
  return priors;
}

/// Solves; then marks the verified pairs whose residual RMS the solution leaves above the
/// bound as rejected and solves again (a repeated texture can verify a wrong rotation: its
/// matches agree with each other, not with the other pairs).
Result<detail::SolveOutput> solveRejecting(detail::SolveInput& in, std::vector<PairLink>& links,
                                           const std::vector<FramePair>& pairs,
                                           const std::vector<Eigen::Matrix3d>& R0, double focal_px,
                                           double rejection_px) {
  for (int round = 0;; ++round) {
    in.matches.clear();
    std::vector<std::size_t> pair_of_match;
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      if (links[p].outcome != PairOutcome::kVerified) continue;
      const FramePair& fp = pairs[p];
      const PairLink& l = links[p];
      for (std::size_t k = 0; k < l.a.size(); ++k) {
        in.matches.push_back({fp.i, fp.j, R0[fp.i] * l.a[k], R0[fp.j] * l.b[k], l.weight[k]});
        pair_of_match.push_back(p);
      }
    }
    Result<detail::SolveOutput> solved = detail::solveCorrections(in);
    if (!solved || round == kRejectionRounds) return solved;
    std::vector<double> sum(pairs.size(), 0.0);
    std::vector<int> count(pairs.size(), 0);
    for (std::size_t m = 0; m < in.matches.size(); ++m) {
      const detail::RayMatch& x = in.matches[m];
      const Vec3 d = expMap(solved->d[x.i]) * x.u - expMap(solved->d[x.j]) * x.v;
      sum[pair_of_match[m]] += d.squaredNorm() * focal_px * focal_px;
      ++count[pair_of_match[m]];
    }
    std::vector<double> rms;
    for (std::size_t p = 0; p < pairs.size(); ++p)
      if (count[p]) rms.push_back(std::sqrt(sum[p] / count[p]));
    if (rms.empty()) return solved;
    std::nth_element(rms.begin(), rms.begin() + std::ptrdiff_t(rms.size() / 2), rms.end());
    const double limit = std::max(rejection_px, kRejectionMedians * rms[rms.size() / 2]);
    std::size_t rejected = 0;
    for (std::size_t p = 0; p < pairs.size(); ++p)
      if (count[p] && std::sqrt(sum[p] / count[p]) > limit) {
        links[p].outcome = PairOutcome::kRejectedBySolve;
        ++rejected;
      }
    if (rejected == 0) return solved;
  }
}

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

/// Pair and frame counts of the report, the frames left on the prior and why, the spans.
void reportLinks(const std::vector<PairLink>& links, const std::vector<FramePair>& pairs,
                 const std::vector<bool>& overlapping,
                 const std::vector<detail::FrameFeatures>& features, const Registration& r,
                 int min_features, RegistrationReport& rep) {
  const std::size_t n = r.frame_index.size();
  std::vector<int> verified(n, 0), inconsistent(n, 0), conclusive(n, 0);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const PairOutcome outcome = links[p].outcome;
    for (std::uint32_t f : {pairs[p].i, pairs[p].j}) {
      verified[f] += outcome == PairOutcome::kVerified;
      inconsistent[f] += outcome == PairOutcome::kInconsistent;
      conclusive[f] += outcome != PairOutcome::kFewMatches;
    }
    rep.pairs_verified += outcome == PairOutcome::kVerified;
    rep.pairs_inconsistent += outcome == PairOutcome::kInconsistent;
    rep.pairs_contradicting_prior += outcome == PairOutcome::kContradictsPrior;
    rep.pairs_rejected_by_solve += outcome == PairOutcome::kRejectedBySolve;
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (verified[k] > 0) {
      ++rep.frames_linked;
      continue;
    }
    const UnlinkedReason why = !overlapping[k] ? UnlinkedReason::kNoOverlap
                               : int(features[k].size()) < min_features
                                   ? UnlinkedReason::kNoFeatures
                               : inconsistent[k] > 0 ? UnlinkedReason::kRotationInconsistent
                                                     : UnlinkedReason::kNoVerifiedPair;
    rep.unlinked.push_back({r.frame_index[k], why});
  }
  rep.inconsistent_spans =
      inconsistentSpans(r.frame_times, r.frame_index, inconsistent, conclusive);
}

/// The prior on its own times, turned by the correction slerped between the frames around
/// each sample (held before the first frame and after the last).
RotationLog correctedLog(const RotationLog& prior, const std::vector<double>& frame_times,
                         const std::vector<Quat>& correction) {
  RotationLog out = prior;
  for (std::size_t s = 0; s < prior.size(); ++s) {
    const auto hi = std::upper_bound(frame_times.begin(), frame_times.end(), prior.t[s]);
    Quat c;
    if (hi == frame_times.begin()) {
      c = correction.front();
    } else if (hi == frame_times.end()) {
      c = correction.back();
    } else {
      const std::size_t b = std::size_t(hi - frame_times.begin()), a = b - 1;
      c = slerp(correction[a], correction[b],
                (prior.t[s] - frame_times[a]) / (frame_times[b] - frame_times[a]));
    }
    out.q_world_body[s] = (c * prior.q_world_body[s]).normalized();
  }
  return out;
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

  // The prior at each frame's capture time, in time order; frames outside it take no part.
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
  parallelFor(n, threads, [&](std::size_t k) {
    if (overlapping[k])
      features[k] =
          detail::detectFeatures(frames.frame(out.frame_index[k]), frames.width, frames.height, o);
  });
  std::size_t feature_total = 0;
  for (const auto& f : features) feature_total += f.size();
  rep.mean_features = feature_total / n;
  rep.stages.detect_s = watch.seconds();

  detail::LinkTimes link_times;
  std::vector<PairLink> links =
      detail::linkPairs(features, pairs, R0, camera, o, threads, link_times);
  rep.stages.match_s = link_times.match_s;
  rep.stages.verify_s = link_times.verify_s;

  watch.restart();
  if (o.progress) o.progress("solve", 0, 1);
  detail::SolveInput in;
  in.frames = n;
  in.focal_px = camera.fx;
  in.ray_huber_px = o.ray_huber_px;
  in.relative_huber_sigmas = o.relative_huber_sigmas;
  in.absolute_sigma_rad = o.absolute_sigma_deg * kRad;
  in.max_iterations = o.max_iterations;
  in.threads = threads;
  in.relative =
      relativePriors(out.frame_times, out.frame_index, gyro_faults, o, rep.frames_in_gyro_faults);
  const Result<detail::SolveOutput> solved =
      solveRejecting(in, links, pairs, R0, camera.fx, o.pair_rejection_px);
  if (!solved) return Failure{solved.reason()};
  if (o.progress) o.progress("solve", 1, 1);
  rep.stages.solve_s = watch.seconds();
  rep.matches_used = in.matches.size();
  rep.residual_rms_px_before = solved->rms_px_before;
  rep.residual_rms_px_after = solved->rms_px_after;
  rep.solver_iterations = solved->iterations;
  rep.solver_converged = solved->converged;
  reportLinks(links, pairs, overlapping, features, out, o.min_inliers, rep);

  std::vector<Quat> correction(n);
  double sum_deg = 0;
  for (std::size_t k = 0; k < n; ++k) {
    correction[k] = expMap(solved->d[k]);
    const double deg = solved->d[k].norm() / kRad;
    sum_deg += deg;
    rep.max_correction_deg = std::max(rep.max_correction_deg, deg);
    out.q_world_cam.push_back((correction[k] * q0[k]).normalized());
  }
  rep.mean_correction_deg = sum_deg / double(n);
  out.rotations = correctedLog(prior, out.frame_times, correction);
  return out;
}

}  // namespace ukfpano::align
