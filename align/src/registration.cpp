#include "ukfpano/align/registration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <thread>

#include "calibration_frames.hpp"
#include "coarse_focal.hpp"
#include "features.hpp"
#include "frame_pairs.hpp"
#include "pair_links.hpp"
#include "rotation_solve.hpp"
#include "stage_progress.hpp"
#include "text_format.hpp"
#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/filter/interpolation.hpp"

namespace ukfpano::align {
namespace {

using detail::FramePair;
using detail::PairLink;
using detail::PairOutcome;

using detail::kRad;
/// Solve-and-reject rounds, and the rejection bound in medians of the pairs' residual RMS.
constexpr int kRejectionRounds = 2;
constexpr double kRejectionMedians = 3.0;
/// The relative prior's sigma is relative_sigma_deg per sqrt of this frame spacing.
constexpr double kRelativeSigmaSpacingS = 0.1;
/// Rotation-inconsistent spans take in runs of up to this many other frames between them.
constexpr std::size_t kMaxBridgedFrames = 2;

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
                                           const std::vector<Eigen::Matrix3d>& R0,
                                           double rejection_px) {
  if (in.lens) in.R0 = R0;
  for (int round = 0;; ++round) {
    in.matches.clear();
    std::vector<std::size_t> pair_of_match;
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      if (links[p].outcome != PairOutcome::kVerified) continue;
      const FramePair& fp = pairs[p];
      const PairLink& l = links[p];
      for (std::size_t k = 0; k < l.a.size(); ++k) {
        in.matches.push_back({fp.i, fp.j, R0[fp.i] * l.a[k], R0[fp.j] * l.b[k], l.weight[k],
                              Eigen::Vector2d(l.px_a[k].x, l.px_a[k].y),
                              Eigen::Vector2d(l.px_b[k].x, l.px_b[k].y)});
        pair_of_match.push_back(p);
      }
    }
    Result<detail::SolveOutput> solved = detail::solveCorrections(in);
    if (!solved || round == kRejectionRounds) return solved;
    std::vector<double> sum(pairs.size(), 0.0);
    std::vector<int> count(pairs.size(), 0);
    for (std::size_t m = 0; m < in.matches.size(); ++m) {
      sum[pair_of_match[m]] += std::pow(detail::residualPx(in, *solved, in.matches[m]), 2);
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

/// The spans of time-consecutive frames whose pairs with many matches mostly fit no rotation;
/// runs of at most kMaxBridgedFrames other frames between two such frames belong to the span
/// (a frame of a forward flight whose few conclusive pairs happened to fit a rotation does not
/// split the flight in two).
std::vector<InconsistentSpan> inconsistentSpans(const std::vector<double>& t,
                                                const std::vector<std::size_t>& index,
                                                const std::vector<int>& inconsistent,
                                                const std::vector<int>& conclusive) {
  std::vector<InconsistentSpan> spans;
  std::size_t last = 0;  // position in t of the last inconsistent frame of spans.back()
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!(conclusive[k] > 0 && 2 * inconsistent[k] > conclusive[k])) continue;
    if (!spans.empty() && k - last <= kMaxBridgedFrames + 1 && index[k] - index[last] == k - last) {
      spans.back().t_end = t[k];
      spans.back().frames = index[k] - spans.back().first_frame + 1;
    } else {
      spans.push_back({t[k], t[k], index[k], 1});
    }
    last = k;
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

using detail::fixed;

/// The largest angle between two frames' optical axes (camera +x), deg.
double largestAxisTurnDeg(const std::vector<Eigen::Matrix3d>& R_world_cam) {
  double min_cos = 1.0;
  for (std::size_t i = 0; i < R_world_cam.size(); ++i)
    for (std::size_t j = i + 1; j < R_world_cam.size(); ++j)
      min_cos = std::min(min_cos, R_world_cam[i].col(0).dot(R_world_cam[j].col(0)));
  return std::acos(std::clamp(min_cos, -1.0, 1.0)) / kRad;
}

/// Failure when the frames mostly translate (more pairs fit no rotation than verify one: the
/// parallax then biases a rotation-only lens) or when the images' focal length is further from
/// the prior's (the coarse estimate) than calibration_max_coarse_disagreement allows: the
/// prior's turns are then wrong (an unestimated gyro bias, a scale error, a wrong IMU-to-camera
/// rotation), and with them the relative priors that hold the focal length's scale.
Status motionConstrainsLens(const std::vector<PairLink>& links, const LensEstimate& e,
                            double focal_px, const RegistrationOptions& o) {
  std::size_t verified = 0, inconsistent = 0;
  for (const PairLink& l : links) {
    verified += l.outcome == PairOutcome::kVerified;
    inconsistent += l.outcome == PairOutcome::kInconsistent;
  }
  if (inconsistent > verified)
    return Failure{std::to_string(inconsistent) + " frame pairs fit no rotation against " +
                   std::to_string(verified) +
                   " that do (the camera translates: parallax): the motion does not constrain "
                   "the focal length"};
  const double ratio = focal_px / e.coarse_focal_px;
  if (!(ratio <= 1 + o.calibration_max_coarse_disagreement &&
        ratio >= 1 / (1 + o.calibration_max_coarse_disagreement)))
    return Failure{"the images give f " + fixed(focal_px, 1) + " px but the prior's turns " +
                   fixed(e.coarse_focal_px, 1) +
                   " px: the prior's rotations are wrong in size (a gyro bias or scale error, a "
                   "wrong IMU-to-camera rotation), and the focal length with them"};
  return {};
}

/// The estimate from the last solve; a Failure when the motion did not determine it (no
/// covariance, a focal length at its bound or less certain than calibration_max_focal_sigma).
Status finishLensEstimate(const detail::SolveOutput& solved,
                          const std::optional<Eigen::Matrix2d>& covariance,
                          const FrameDigest& frames, const RegistrationOptions& o,
                          LensEstimate& e) {
  const detail::LensIntrinsics& l = *solved.lens;
  e.family = l.family;
  e.width = frames.width;
  e.height = frames.height;
  e.focal_px = l.focal_px;
  e.k1 = l.k1;
  e.cx = l.cx;
  e.cy = l.cy;
  if (o.hold_lens) return {};
  if (!covariance)
    return Failure{"the solve leaves the focal length and k1 undetermined (f " +
                   fixed(l.focal_px, 1) + " px): the motion does not constrain them"};
  const Eigen::Matrix2d& c = *covariance;
  e.focal_sigma_px = std::sqrt(std::max(c(0, 0), 0.0));
  e.k1_sigma = std::sqrt(std::max(c(1, 1), 0.0));
  e.focal_k1_correlation =
      e.focal_sigma_px > 0 && e.k1_sigma > 0 ? c(0, 1) / (e.focal_sigma_px * e.k1_sigma) : 0.0;
  if (!(e.focal_sigma_px <= o.calibration_max_focal_sigma * l.focal_px))
    return Failure{"the motion does not constrain the focal length: f " + fixed(l.focal_px, 1) +
                   " +- " + fixed(e.focal_sigma_px, 1) + " px (more than " +
                   fixed(100 * o.calibration_max_focal_sigma, 1) + " %)"};
  return {};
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

/// Registration of every frame with a prior, in one pass (calibrating on all of them when
/// RegistrationOptions::calibrate is set).
Result<Registration> registerFrames(const FrameDigest& frames, const render::CameraModel& camera,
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

  // Self-calibration: the lens starts from the camera model's focal and principal point.
  detail::Lens lens{camera, std::nullopt};
  if (o.calibrate) {
    lens.intrinsics = detail::LensIntrinsics{*o.calibrate, camera.fx, o.calibration_start_k1,
                                             camera.cx, camera.cy};
    const double turn_deg = largestAxisTurnDeg(R0);
    if (turn_deg < o.calibration_min_turn_deg && !o.hold_lens)
      return Failure{"cannot self-calibrate the lens: the prior turns the optical axis by " +
                     fixed(turn_deg, 2) + " deg over the frames (at least " +
                     fixed(o.calibration_min_turn_deg, 1) +
                     " deg needed: the motion does not constrain the focal length)"};
    rep.lens = LensEstimate{};
    rep.lens->turn_deg = turn_deg;
    rep.lens->frames = n;
    rep.lens->t_start = out.frame_times.front();
    rep.lens->t_end = out.frame_times.back();
  }

  std::vector<bool> overlapping;
  std::vector<FramePair> pairs =
      detail::candidatePairs(R0, lens, o.pairs, o.threads, o.seed, overlapping);
  rep.pairs_tried = pairs.size();
  rep.stages.pairs_s = watch.seconds();

  watch.restart();
  const auto* detected = frames.featuresFor(featureSettings(o));
  UKFPANO_ENSURE(detected != nullptr);
  std::vector<detail::FrameFeatures> features(n);
  parallelFor(n, threads, [&](std::size_t k) {
    // Calibrating, the starting lens may see overlaps where there are none and miss others.
    if (overlapping[k] || o.calibrate)
      features[k] = detail::finishFeatures(*(*detected)[out.frame_index[k]], o);
  });
  std::size_t feature_total = 0;
  for (const auto& f : features) feature_total += f.size();
  rep.mean_features = feature_total / n;
  rep.stages.detect_s = watch.seconds();

  if (o.calibrate && !o.hold_lens) {
    watch.restart();
    const Result<detail::CoarseFocal> coarse = detail::coarseFocal(
        features, R0, *lens.intrinsics, frames.width, frames.height, o, threads);
    if (!coarse) return Failure{"cannot self-calibrate the lens: " + coarse.reason()};
    lens.intrinsics->focal_px = coarse->focal_px;
    rep.lens->coarse_focal_px = coarse->focal_px;
    rep.stages.calibrate_s = watch.seconds();
    watch.restart();
    pairs = detail::candidatePairs(R0, lens, o.pairs, o.threads, o.seed, overlapping);
    rep.pairs_tried = pairs.size();
    rep.stages.pairs_s += watch.seconds();
  }

  detail::SolveInput in;
  in.frames = n;
  in.ray_huber_px = o.ray_huber_px;
  in.relative_huber_sigmas = o.relative_huber_sigmas;
  in.absolute_sigma_rad = o.absolute_sigma_deg * kRad;
  in.max_iterations = o.max_iterations;
  in.threads = threads;
  in.relative =
      relativePriors(out.frame_times, out.frame_index, gyro_faults, o, rep.frames_in_gyro_faults);
  // Calibrating: link, solve with the lens free, and link again with the solved lens (the
  // verification and the matching windows depend on it) until the focal length settles.
  std::vector<PairLink> links;
  Result<detail::SolveOutput> solved = Failure{"no solve"};
  for (int round = 1;; ++round) {
    detail::LinkTimes link_times;
    links = detail::linkPairs(features, pairs, R0, lens, o, threads, link_times);
    rep.stages.match_s += link_times.match_s;
    rep.stages.verify_s += link_times.verify_s;

    watch.restart();
    if (o.progress) o.progress("solve", 0, 1);
    in.focal_px = lens.focalPx();
    in.lens = lens.intrinsics;
    in.hold_lens = o.hold_lens;
    solved = solveRejecting(in, links, pairs, R0, o.pair_rejection_px);
    if (!solved) return Failure{solved.reason()};
    if (o.progress) o.progress("solve", 1, 1);
    rep.stages.solve_s += watch.seconds();
    if (!o.calibrate) break;
    const double change = std::abs(solved->lens->focal_px / lens.focalPx() - 1.0);
    lens.intrinsics = *solved->lens;
    rep.lens->rounds = round;
    if (o.hold_lens || change < o.calibration_focal_tolerance || round >= o.calibration_rounds)
      break;
    watch.restart();
    pairs = detail::candidatePairs(R0, lens, o.pairs, o.threads, o.seed, overlapping);
    rep.pairs_tried = pairs.size();
    rep.stages.pairs_s += watch.seconds();
  }
  if (o.calibrate && !o.hold_lens) {
    const Status motion_ok = motionConstrainsLens(links, *rep.lens, solved->lens->focal_px, o);
    if (!motion_ok) return Failure{"cannot self-calibrate the lens: " + motion_ok.reason()};
  }
  if (o.calibrate) {
    const Status lens_ok =
        finishLensEstimate(*solved, detail::lensCovariance(in, *solved), frames, o, *rep.lens);
    if (!lens_ok) return Failure{"cannot self-calibrate the lens: " + lens_ok.reason()};
  }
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

}  // namespace

render::CameraModel lensCameraModel(const LensEstimate& lens) {
  const bool fisheye = lens.family == LensFamily::kFisheye;
  return render::makeLens(fisheye ? render::CameraKind::kFisheye : render::CameraKind::kRadTan,
                          lens.width, lens.height, float(lens.focal_px), float(lens.focal_px),
                          float(lens.cx), float(lens.cy), {float(lens.k1), 0, 0, 0, 0});
}

Result<Registration> refineRotations(const FrameStack& frames, const render::CameraModel& camera,
                                     const RotationLog& prior, double time_offset_s,
                                     const std::vector<FaultInterval>& gyro_faults,
                                     const RegistrationOptions& o) {
  const Stopwatch watch;
  const FrameDigest digest = digestFrames(
      frames,
      {.time_offset_levels = false, .features = {featureSettings(o)}, .threads = o.threads});
  const double detect_s = watch.seconds();
  Result<Registration> r = refineRotations(digest, camera, prior, time_offset_s, gyro_faults, o);
  if (!r) return r;
  // The detection ran in the digest here (every frame's, once).
  Registration out = std::move(r).value();
  out.report.stages.detect_s += detect_s;
  return out;
}

Result<Registration> refineRotations(const FrameDigest& frames, const render::CameraModel& camera,
                                     const RotationLog& prior, double time_offset_s,
                                     const std::vector<FaultInterval>& gyro_faults,
                                     const RegistrationOptions& o) {
  if (!o.calibrate || o.hold_lens)
    return registerFrames(frames, camera, prior, time_offset_s, gyro_faults, o);
  const std::optional<std::vector<std::size_t>> turning =
      detail::turningFrames(frames.ts, prior, time_offset_s, o);
  if (!turning) return registerFrames(frames, camera, prior, time_offset_s, gyro_faults, o);
  // The lens from the frames where the prior turns, then every frame through that lens.
  Result<Registration> calibrated =
      registerFrames(frames.subset(*turning), camera, prior, time_offset_s, gyro_faults, o);
  if (!calibrated)
    return Failure{calibrated.reason() + " (calibrating on the " + std::to_string(turning->size()) +
                   " of " + std::to_string(frames.count()) +
                   " frames where the prior turns at least " +
                   fixed(100 * o.calibration_min_rate_of_peak, 0) + " % of its fastest)"};
  const LensEstimate lens = *calibrated->report.lens;
  RegistrationOptions through_lens = o;
  through_lens.calibrate.reset();
  Result<Registration> all = registerFrames(frames, lensCameraModel(lens), prior, time_offset_s,
                                            gyro_faults, through_lens);
  if (!all) return all;
  Registration out = std::move(all).value();
  out.report.lens = lens;
  // The stages count both passes.
  RegistrationReport::Stages& st = out.report.stages;
  const RegistrationReport::Stages& cal = calibrated->report.stages;
  st.pairs_s += cal.pairs_s;
  st.detect_s += cal.detect_s;
  st.match_s += cal.match_s;
  st.verify_s += cal.verify_s;
  st.solve_s += cal.solve_s;
  st.calibrate_s = cal.calibrate_s;
  return out;
}

}  // namespace ukfpano::align
