#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <numeric>
#include <span>
#include <thread>

#include "frame_pairs.hpp"
#include "lens.hpp"
#include "ukfpano/align/detail/photometric_residuals.hpp"
#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/align/photometric.hpp"
#include "ukfpano/align/registration.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"
#include "ukfpano/core/stopwatch.hpp"

namespace ukfpano::align {
namespace {

using detail::logVignetting;
using detail::PhotometricSample;
using detail::sampleResiduals;

/// A pair's samples, both directions, as one residual block (detail::pairSampleResiduals)
/// over the log gains of samples.front()'s frames i and j (G each) and the fall-off (3). A
/// block per pair, not per sample: Ceres's cost per residual block (building the problem,
/// evaluating, forming J^T J) was most of the estimate's time
/// (docs/rendering.md#exposure-and-vignetting).
template <int G>
class PairSamplesCost final : public ceres::CostFunction {
 public:
  /// `samples` outlives the cost (the solve).
  PairSamplesCost(std::span<const PhotometricSample> samples, double huber)
      : samples_(samples), huber_(huber) {
    set_num_residuals(int(3 * samples_.size()));
    *mutable_parameter_block_sizes() = {G, G, 3};
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    return detail::pairSampleResiduals<G>(samples_, parameters, huber_, residuals, jacobians);
  }

 private:
  std::span<const PhotometricSample> samples_;
  double huber_;
};

/// x / sigma: the weak priors.
template <int N>
struct PhotometricPriorCost {
  double inv_sigma;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int k = 0; k < N; ++k) r[k] = x[k] * inv_sigma;
    return true;
  }
};

/// The grid's bilinear value at frame pixel uv (NaN in a channel where a neighbour is clipped),
/// or false where uv is off the grid's centres.
bool gridAt(const std::vector<float>& grid, int gw, int gh, glm::vec2 uv, double out[3]) {
  constexpr float B = float(FrameDigest::kPhotometricBlock);
  const float gx = (uv.x - 0.5f * (B - 1.0f)) / B, gy = (uv.y - 0.5f * (B - 1.0f)) / B;
  const float fx = std::floor(gx), fy = std::floor(gy);
  const int x0 = int(fx), y0 = int(fy);
  if (x0 < 0 || y0 < 0 || x0 + 1 >= gw || y0 + 1 >= gh) return false;
  const float tx = gx - fx, ty = gy - fy;
  const auto at = [&](int x, int y, int c) {
    return grid[(std::size_t(y) * std::size_t(gw) + std::size_t(x)) * 3 + std::size_t(c)];
  };
  for (int c = 0; c < 3; ++c)
    out[c] = (1 - ty) * ((1 - tx) * at(x0, y0, c) + tx * at(x0 + 1, y0, c)) +
             ty * ((1 - tx) * at(x0, y0 + 1, c) + tx * at(x0 + 1, y0 + 1, c));
  return true;
}

/// r^2 in half-diagonals^2 of frame pixel uv (render::vignettingFactor's, in double).
double radius2(const render::CameraModel& cam, glm::vec2 uv) {
  const double du = uv.x - cam.cx, dv = uv.y - cam.cy;
  return (du * du + dv * dv) * 4.0 /
         (double(cam.width) * cam.width + double(cam.height) * cam.height);
}

/// Samples of frame a's grid seen in frame b (entries of `frames`), at most `cap`, spread
/// over the overlap, written from out[0]; their number.
std::size_t sampleDirection(const FrameDigest& digest, const render::MatchedFrames& frames,
                            const render::CameraModel& cam, const PhotometricOptions& o,
                            std::size_t cap, std::uint32_t a, std::uint32_t b,
                            PhotometricSample* out) {
  constexpr int B = FrameDigest::kPhotometricBlock;
  const int gw = digest.photometricGridWidth(), gh = digest.photometricGridHeight();
  const std::vector<float>& ga = digest.photometric_grid[frames.frame_index[a]];
  const std::vector<float>& gb = digest.photometric_grid[frames.frame_index[b]];
  const glm::mat3 R_b_a = glm::transpose(frames.R_world_cam[b]) * frames.R_world_cam[a];
  std::vector<PhotometricSample> found;
  // NaN (clipped) fails the comparison too.
  const auto usable = [&](double v) { return v > double(o.min_level); };
  // Every block would cost a projection each for a few samples kept: a stride instead.
  const int stride = std::max(1, int(std::sqrt(double(gw) * double(gh) / (4.0 * double(cap)))));
  for (int by = stride / 2; by < gh; by += stride)
    for (int bx = stride / 2; bx < gw; bx += stride) {
      const float* va = ga.data() + (std::size_t(by) * std::size_t(gw) + std::size_t(bx)) * 3;
      if (!usable(va[0]) && !usable(va[1]) && !usable(va[2])) continue;
      const glm::vec2 p(float(bx * B) + 0.5f * float(B - 1), float(by * B) + 0.5f * float(B - 1));
      const auto q = render::projectToCamera(cam, R_b_a * render::cameraRay(cam, p.x, p.y));
      if (!q) continue;
      double vb[3];
      if (!gridAt(gb, gw, gh, *q, vb)) continue;
      PhotometricSample s;
      for (int c = 0; c < 3; ++c) {
        if (!usable(va[c]) || !usable(vb[c])) continue;
        s.channels |= std::uint8_t(1u << c);
        s.log_i[c] = std::log(double(va[c]));
        s.log_j[c] = std::log(vb[c]);
      }
      if (!s.channels) continue;
      s.i = a;
      s.j = b;
      s.s_i = radius2(cam, p);
      s.s_j = radius2(cam, *q);
      found.push_back(s);
    }
  if (found.size() <= cap) return std::size_t(std::copy(found.begin(), found.end(), out) - out);
  // Evenly through the overlap (row-major order spreads them over its rows).
  for (std::size_t k = 0; k < cap; ++k) out[k] = found[k * found.size() / cap];
  return cap;
}

/// Both directions of pair p, written from out[0] (room for 2 cap); their number.
std::size_t samplePair(const FrameDigest& digest, const render::MatchedFrames& frames,
                       const render::CameraModel& cam, const PhotometricOptions& o, std::size_t cap,
                       const detail::FramePair& p, PhotometricSample* out) {
  const std::size_t n = sampleDirection(digest, frames, cam, o, cap, p.i, p.j, out);
  return n + sampleDirection(digest, frames, cam, o, cap, p.j, p.i, out + n);
}

/// Both directions of pair p, appended to `out`.
void appendPair(const FrameDigest& digest, const render::MatchedFrames& frames,
                const render::CameraModel& cam, const PhotometricOptions& o, std::size_t cap,
                const detail::FramePair& p, std::vector<PhotometricSample>& out) {
  const std::size_t n = out.size();
  out.resize(n + 2 * cap);
  out.resize(n + samplePair(digest, frames, cam, o, cap, p, out.data() + n));
}

Failure noSamples(std::size_t pairs) {
  return Failure{"no overlapping frames share unclipped pixels (" + std::to_string(pairs) +
                 " pairs tried)"};
}

template <int G>
double logRatioRms(const std::vector<PhotometricSample>& samples,
                   const std::vector<std::array<double, 3>>& log_gain, const double v[3]) {
  double sum = 0;
  std::size_t terms = 0;
  for (const PhotometricSample& s : samples) {
    double r[3];
    if (!sampleResiduals<G>(s, log_gain[s.i].data(), log_gain[s.j].data(), v, r)) continue;
    sum += r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    terms += std::size_t(std::popcount(s.channels));
  }
  return terms ? std::sqrt(sum / double(terms)) : 0.0;
}

/// The priors on every log gain and on the fall-off; the fall-off held when o.vignetting is off
/// or `hold_vignetting`.
template <int G>
void addPriors(ceres::Problem& problem, std::vector<std::array<double, 3>>& log_gain, double v[3],
               const PhotometricOptions& o, bool hold_vignetting) {
  for (auto& g : log_gain)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PhotometricPriorCost<G>, G, G>(
                                 new PhotometricPriorCost<G>{1.0 / o.gain_prior_sigma}),
                             nullptr, g.data());
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PhotometricPriorCost<3>, 3, 3>(
                               new PhotometricPriorCost<3>{1.0 / o.vignetting_prior_sigma}),
                           nullptr, v);
  if (!o.vignetting || hold_vignetting) problem.SetParameterBlockConstant(v);
}

/// Solves `problem`; the number of iterations, or why it failed. Sparse Cholesky while every
/// sample is a residual; conjugate gradients for a long recording, whose random partners link
/// distant frames so that the Cholesky factor of thousands of gains fills in.
Result<int> solve(ceres::Problem& problem, const PhotometricOptions& o, bool long_recording) {
  ceres::Solver::Options so;
  so.linear_solver_type = long_recording ? ceres::CGNR : ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = int(o.threads ? o.threads : std::max(1u, std::thread::hardware_concurrency()));
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) return Failure{"photometric solve failed: " + summary.message};
  return int(summary.iterations.size()) - 1;
}

/// Every sample a residual: the gains and the fall-off together. `samples` holds each pair's
/// samples (both directions) next to each other, as samplePair writes them.
template <int G>
Result<int> solveJoint(const std::vector<PhotometricSample>& samples, const PhotometricOptions& o,
                       bool long_recording, std::vector<std::array<double, 3>>& log_gain,
                       double v[3]) {
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  const auto samePair = [](const PhotometricSample& a, const PhotometricSample& b) {
    return std::minmax(a.i, a.j) == std::minmax(b.i, b.j);
  };
  for (std::size_t begin = 0, end = 0; begin < samples.size(); begin = end) {
    for (end = begin + 1; end < samples.size() && samePair(samples[begin], samples[end]); ++end) {
    }
    const PhotometricSample& s = samples[begin];
    problem.AddResidualBlock(
        new PairSamplesCost<G>(std::span(samples).subspan(begin, end - begin), o.huber_log),
        nullptr, log_gain[s.i].data(), log_gain[s.j].data(), v);
  }
  addPriors<G>(problem, log_gain, v, o, false);
  return solve(problem, o, long_recording);
}

/// One pair's log ratios with the fall-off divided out, per gain (G = 1: all channels pooled):
/// their Huber location (the pair's log gain ratio) and, for the RMS, their count, sum and sum
/// of squares.
struct PairRatio {
  std::uint32_t i = 0, j = 0;
  std::array<double, 3> location{}, count{}, sum{}, sum2{};
  std::size_t samples = 0;  ///< grid samples of both directions
  double raw2 = 0;          ///< sum of the squared log ratios as sampled (no gains, no fall-off)
  std::size_t terms = 0;    ///< channels in raw2
};

/// Huber M-estimate of location with scale `delta`, by reweighting from the median.
double huberLocation(std::vector<double>& x, double delta) {
  std::nth_element(x.begin(), x.begin() + std::ptrdiff_t(x.size() / 2), x.end());
  double mu = x[x.size() / 2];
  constexpr int kRounds = 20;
  constexpr double kTolerance = 1e-9;
  for (int round = 0; round < kRounds; ++round) {
    double wsum = 0, wx = 0;
    for (const double xi : x) {
      const double w = std::min(1.0, delta / std::max(std::abs(xi - mu), 1e-300));
      wsum += w;
      wx += w * xi;
    }
    const double next = wx / wsum;
    const bool settled = std::abs(next - mu) < kTolerance;
    mu = next;
    if (settled) break;
  }
  return mu;
}

/// sqrt(count) x (location - (log g_i - log g_j)) per gain: a pair's samples' least-squares
/// residuals, less their scatter about the location (a constant).
template <int G>
struct PairRatioCost {
  std::array<double, 3> location, sqrt_count;
  template <typename T>
  bool operator()(const T* gi, const T* gj, T* r) const {
    for (int g = 0; g < G; ++g) r[g] = sqrt_count[g] * (location[g] - (gi[g] - gj[g]));
    return true;
  }
};

/// The gauge: mean log gain 0 (per channel) over the frames with a rotation. The data terms
/// see only differences, so the shift changes nothing else.
template <int G>
void fixGauge(std::vector<std::array<double, 3>>& log_gain) {
  for (int c = 0; c < G; ++c) {
    double mean = 0;
    for (const auto& g : log_gain) mean += g[std::size_t(c)];
    mean /= double(log_gain.size());
    for (auto& g : log_gain) g[std::size_t(c)] -= mean;
  }
}

template <int G>
Result<PhotometricEstimate> finish(const FrameDigest& digest, const render::MatchedFrames& frames,
                                   const render::CameraModel& cam,
                                   const std::vector<std::array<double, 3>>& log_gain,
                                   const double v[3], PhotometricReport report,
                                   const Stopwatch& watch) {
  PhotometricEstimate e;
  e.model.vignetting = {float(v[0]), float(v[1]), float(v[2])};
  if (const auto problem_text = render::vignettingProblem(cam, e.model.vignetting))
    return Failure{"the estimated " + *problem_text};
  e.model.gains.assign(digest.count(), glm::vec3(1.0f));
  for (std::size_t k = 0; k < log_gain.size(); ++k) {
    const auto& g = log_gain[k];
    e.model.gains[frames.frame_index[k]] =
        G == 3 ? glm::vec3(float(std::exp(g[0])), float(std::exp(g[1])), float(std::exp(g[2])))
               : glm::vec3(float(std::exp(g[0])));
  }
  e.report = report;
  e.report.solve_s = watch.seconds();
  return e;
}

/// Every sample of every pair a residual of one solve.
template <int G>
Result<PhotometricEstimate> solveAllSamples(const FrameDigest& digest,
                                            const render::MatchedFrames& frames,
                                            const render::CameraModel& cam,
                                            const PhotometricOptions& o,
                                            const std::vector<PhotometricSample>& samples,
                                            PhotometricReport report, const Stopwatch& watch) {
  std::vector<std::array<double, 3>> log_gain(frames.frame_index.size(), {0.0, 0.0, 0.0});
  double v[3] = {0.0, 0.0, 0.0};
  report.rms_before = logRatioRms<G>(samples, log_gain, v);
  const Result<int> iterations = solveJoint<G>(samples, o, false, log_gain, v);
  if (!iterations) return Failure{iterations.reason()};
  report.iterations = *iterations;
  fixGauge<G>(log_gain);
  report.rms_after = logRatioRms<G>(samples, log_gain, v);
  return finish<G>(digest, frames, cam, log_gain, v, report, watch);
}

/// Pair p's samples (both directions, at most `cap` each) reduced to its PairRatio under the
/// fall-off v; all counts 0 when it has none.
template <int G>
PairRatio pairRatio(const FrameDigest& digest, const render::MatchedFrames& frames,
                    const render::CameraModel& cam, const PhotometricOptions& o, std::size_t cap,
                    const detail::FramePair& p, const double v[3]) {
  std::vector<PhotometricSample> samples;
  appendPair(digest, frames, cam, o, cap, p, samples);
  PairRatio r{.i = p.i, .j = p.j, .samples = samples.size()};
  std::array<std::vector<double>, 3> x;
  for (const PhotometricSample& s : samples) {
    for (int c = 0; c < 3; ++c)
      if ((s.channels >> c) & 1u) {
        const double raw = s.log_i[c] - s.log_j[c];
        r.raw2 += raw * raw;
        ++r.terms;
      }
    double lv_i, lv_j;
    if (!logVignetting(v, s.s_i, lv_i) || !logVignetting(v, s.s_j, lv_j)) continue;
    // The second direction's samples see the pair from frame j.
    const double sign = s.i == p.i ? 1.0 : -1.0;
    for (int c = 0; c < 3; ++c)
      if ((s.channels >> c) & 1u)
        x[std::size_t(G == 3 ? c : 0)].push_back(sign * (s.log_i[c] - s.log_j[c] - lv_i + lv_j));
  }
  for (std::size_t g = 0; g < std::size_t(G); ++g) {
    if (x[g].empty()) continue;
    r.count[g] = double(x[g].size());
    for (const double xi : x[g]) {
      r.sum[g] += xi;
      r.sum2[g] += xi * xi;
    }
    r.location[g] = huberLocation(x[g], o.huber_log);
  }
  return r;
}

/// A long recording, whose samples would not fit o.max_samples: the fall-off from the samples
/// of every k-th pair (a joint solve that fits the budget), then, with it held, each pair's
/// log gain ratio from all its samples and the gains from those ratios. With the fall-off
/// held, a pair's samples enter the solve only through their mean (their least-squares
/// residuals are the scatter about it, a constant, plus count x the mean's), so the gains
/// see every sample at a residual per pair.
template <int G>
Result<PhotometricEstimate> solvePairRatios(
    const FrameDigest& digest, const render::MatchedFrames& frames, const render::CameraModel& cam,
    const PhotometricOptions& o, const std::vector<detail::FramePair>& pairs, std::size_t cap,
    PhotometricReport report, const Stopwatch& watch) {
  const std::size_t n = frames.frame_index.size();
  std::vector<std::array<double, 3>> log_gain(n, {0.0, 0.0, 0.0});
  double v[3] = {0.0, 0.0, 0.0};
  if (o.vignetting) {
    const std::size_t stride =
        (pairs.size() * 2 * cap + std::size_t(o.max_samples) - 1) / std::size_t(o.max_samples);
    std::vector<PhotometricSample> samples;
    for (std::size_t k = 0; k < pairs.size(); k += stride) {
      appendPair(digest, frames, cam, o, cap, pairs[k], samples);
      ++report.fall_off_pairs;
    }
    if (samples.empty()) return Failure{"no pair sampled for the fall-off has samples"};
    const Result<int> fitted = solveJoint<G>(samples, o, true, log_gain, v);
    if (!fitted) return Failure{fitted.reason()};
    log_gain.assign(n, {0.0, 0.0, 0.0});
  }

  // Each pair on its own (in parallel), gathered in pair order.
  std::vector<PairRatio> ratios(pairs.size());
  parallelFor(pairs.size(), o.threads, [&](std::size_t k) {
    ratios[k] = pairRatio<G>(digest, frames, cam, o, cap, pairs[k], v);
  });
  std::vector<bool> linked(n, false);
  double before2 = 0;
  std::size_t terms = 0;
  for (const PairRatio& r : ratios) {
    report.samples += r.samples;
    before2 += r.raw2;
    terms += r.terms;
  }
  std::erase_if(ratios,
                [](const PairRatio& r) { return r.count[0] + r.count[1] + r.count[2] == 0; });
  for (const PairRatio& r : ratios) linked[r.i] = linked[r.j] = true;
  report.pairs = ratios.size();
  report.sample_s = watch.seconds() - report.pairs_s;
  report.linked = std::size_t(std::count(linked.begin(), linked.end(), true));
  if (ratios.empty()) return noSamples(pairs.size());
  report.rms_before = terms ? std::sqrt(before2 / double(terms)) : 0.0;

  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (const PairRatio& r : ratios) {
    PairRatioCost<G> cost{.location = r.location, .sqrt_count = {}};
    double count = 0;
    for (int g = 0; g < G; ++g) {
      cost.sqrt_count[std::size_t(g)] = std::sqrt(r.count[std::size_t(g)]);
      count += r.count[std::size_t(g)];
    }
    // Huber on the pair: quadratic while its ratio is within huber_log of the gains'.
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PairRatioCost<G>, G, G, G>(new PairRatioCost<G>(cost)),
        new ceres::HuberLoss(o.huber_log * std::sqrt(count)), log_gain[r.i].data(),
        log_gain[r.j].data());
  }
  addPriors<G>(problem, log_gain, v, o, true);
  const Result<int> iterations = solve(problem, o, true);
  if (!iterations) return Failure{iterations.reason()};
  report.iterations = *iterations;
  fixGauge<G>(log_gain);

  double after2 = 0, count = 0;
  for (const PairRatio& r : ratios)
    for (std::size_t g = 0; g < std::size_t(G); ++g) {
      const double d = log_gain[r.i][g] - log_gain[r.j][g];
      after2 += r.sum2[g] - 2.0 * d * r.sum[g] + r.count[g] * d * d;
      count += r.count[g];
    }
  report.rms_after = count > 0 ? std::sqrt(std::max(0.0, after2) / count) : 0.0;
  return finish<G>(digest, frames, cam, log_gain, v, report, watch);
}

}  // namespace

Result<PhotometricEstimate> estimatePhotometric(const FrameDigest& digest,
                                                const render::MatchedFrames& frames,
                                                const render::CameraModel& camera,
                                                const PhotometricOptions& o) {
  UKFPANO_ENSURE(frames.frame_index.size() == frames.R_world_cam.size());
  UKFPANO_ENSURE(digest.width == camera.width && digest.height == camera.height);
  UKFPANO_ENSURE(o.max_samples > 0);
  const Stopwatch watch;
  if (digest.photometric_grid.size() != digest.count())
    return Failure{"the frame digest holds no photometric grids"};
  for (std::uint32_t k : frames.frame_index) UKFPANO_ENSURE(k < digest.count());
  PhotometricReport report;
  report.frames = frames.frame_index.size();
  if (report.frames < 2) return Failure{"fewer than two frames have a rotation"};

  std::vector<Eigen::Matrix3d> R(frames.R_world_cam.size());
  for (std::size_t k = 0; k < R.size(); ++k)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R[k](r, c) = double(frames.R_world_cam[k][c][r]);
  std::vector<bool> overlapping;
  const std::vector<detail::FramePair> pairs =
      detail::candidatePairs(R, detail::Lens{camera, std::nullopt}, o.pairs, o.threads,
                             RegistrationOptions{}.seed, overlapping);
  report.pairs_s = watch.seconds();

  const std::size_t cap = std::size_t(std::max(1, o.max_samples_per_pair));
  if (pairs.size() * 2 * cap > std::size_t(o.max_samples)) {
    return o.per_channel ? solvePairRatios<3>(digest, frames, camera, o, pairs, cap, report, watch)
                         : solvePairRatios<1>(digest, frames, camera, o, pairs, cap, report, watch);
  }
  // Each pair on its own (in parallel) into its slot of 2 cap samples, then packed in pair
  // order. One allocation, here: vectors grown by the worker threads stayed resident in their
  // malloc arenas after the estimate (about 86 MB more under the render pass for 1113 frames).
  std::vector<PhotometricSample> samples(pairs.size() * 2 * cap);
  std::vector<std::size_t> found(pairs.size());
  parallelFor(pairs.size(), o.threads, [&](std::size_t k) {
    found[k] = samplePair(digest, frames, camera, o, cap, pairs[k], &samples[k * 2 * cap]);
  });
  std::vector<bool> linked(report.frames, false);
  std::size_t packed = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (found[k] == 0) continue;
    if (packed != k * 2 * cap)  // std::copy_n's ranges must not overlap at their start
      std::copy_n(samples.begin() + std::ptrdiff_t(k * 2 * cap), found[k],
                  samples.begin() + std::ptrdiff_t(packed));
    packed += found[k];
    ++report.pairs;
    linked[pairs[k].i] = linked[pairs[k].j] = true;
  }
  samples.resize(packed);
  report.samples = samples.size();
  report.sample_s = watch.seconds() - report.pairs_s;
  report.linked = std::size_t(std::count(linked.begin(), linked.end(), true));
  if (samples.empty()) return noSamples(pairs.size());
  return o.per_channel ? solveAllSamples<3>(digest, frames, camera, o, samples, report, watch)
                       : solveAllSamples<1>(digest, frames, camera, o, samples, report, watch);
}

}  // namespace ukfpano::align
