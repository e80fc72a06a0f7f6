// R_cam_imu, gyro bias and clock offset from the gyro against the image motion
// (align/include/ukfpano/align/imu_to_camera.hpp, docs/alignment.md).
#include "ukfpano/align/imu_to_camera.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "parabolic_minimum.hpp"
#include "text_format.hpp"
#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/filter/imu_to_camera.hpp"

namespace ukfpano::align {
namespace {

using detail::parabolicMinimum;

constexpr double kPi = 3.14159265358979323846;
using detail::kRad;
constexpr double kPriorBiasRadS2 = 1.0;  ///< prior variance of the bias, (rad/s)^2
constexpr int kGaussNewtonIterations = 12;
constexpr int kBiasIterations = 4;
constexpr int kBiasPasses = 3;              ///< gyro integrations with the bias found so far
constexpr int kFineHalfSteps = 2;           ///< fine scan: +- this many coarse steps
constexpr double kUniquenessWindowS = 0.1;  ///< "another offset" lies further away than this
constexpr double kMaxGyroGapS = 0.1;        ///< a pair over a longer gyro gap is left out
constexpr double kOtherStartGain = 0.9;     ///< the Kabsch start must fit this much better

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6d = Eigen::Matrix<double, 6, 1>;

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

class Gyro {
 public:
  explicit Gyro(const ImuLog& log) : log_(log) {}
  double front() const { return log_.front().t; }
  double back() const { return log_.back().t; }

  Vec3 rate(double t) const {
    const auto it = std::upper_bound(log_.begin(), log_.end(), t,
                                     [](double x, const ImuSample& s) { return x < s.t; });
    if (it == log_.begin()) return log_.front().gyro_rad_s;
    if (it == log_.end()) return log_.back().gyro_rad_s;
    const ImuSample& hi = *it;
    const ImuSample& lo = *(it - 1);
    const double s = (t - lo.t) / (hi.t - lo.t);
    return (1 - s) * lo.gyro_rad_s + s * hi.gyro_rad_s;
  }

  /// Log of the product of Exp((omega - bias) dt) over [t0, t1], split at the samples, the rate
  /// at each piece's midpoint: the body-frame rotation vector from t0 to t1, IMU axes.
  Vec3 integrate(double t0, double t1, const Vec3& bias) const {
    auto it = std::upper_bound(log_.begin(), log_.end(), t0,
                               [](double x, const ImuSample& s) { return x < s.t; });
    Quat q = Quat::Identity();
    double a = t0;
    while (a < t1) {
      const double b = it != log_.end() ? std::min(it->t, t1) : t1;
      if (b > a) q = q * expMap((rate(0.5 * (a + b)) - bias) * (b - a));
      a = b;
      if (it != log_.end()) ++it;
    }
    return logMap(q);
  }

  /// The largest sample spacing within [t0, t1].
  double largestGap(double t0, double t1) const {
    auto it = std::upper_bound(log_.begin(), log_.end(), t0,
                               [](double x, const ImuSample& s) { return x < s.t; });
    double gap = 0, prev = t0;
    for (; it != log_.end() && it->t <= t1; ++it) {
      gap = std::max(gap, it->t - prev);
      prev = it->t;
    }
    return std::max(gap, t1 - prev);
  }

 private:
  const ImuLog& log_;
};

struct PairData {
  Vec3 theta_cam;  ///< rad, camera frame, from frame i to frame j
  double t_i = 0, t_j = 0;
  Mat3 W = Mat3::Identity();  ///< ImageRotation::weight
};

double huberRho(double r, double c) { return r <= c ? 0.5 * r * r : c * (r - 0.5 * c); }
double huberWeight(double r, double c) { return r <= c ? 1.0 : c / r; }

struct Fit {
  Mat3 R = Mat3::Identity();
  Vec3 b = Vec3::Zero();
  double cost = std::numeric_limits<double>::max();  ///< mean Huber rho per pair, rad^2
};

class Problem {
 public:
  Problem(std::vector<PairData> pairs, const Gyro& gyro, const ImuToCameraOptions& o)
      : pairs_(std::move(pairs)), gyro_(gyro), c_(o.robust_deg * kRad) {}

  std::size_t size() const { return pairs_.size(); }

  /// theta_imu of every pair at offset d (capture times ts - d), with `bias` subtracted.
  std::vector<Vec3> integrate(double d, const Vec3& bias) const {
    std::vector<Vec3> out;
    for (const PairData& p : pairs_) out.push_back(gyro_.integrate(p.t_i - d, p.t_j - d, bias));
    return out;
  }

  Vec3 residual(std::size_t k, const Vec3& theta_imu, const Mat3& R, const Vec3& b) const {
    const PairData& p = pairs_[k];
    return p.theta_cam - R * (theta_imu - (p.t_j - p.t_i) * b);
  }

  /// The residual's size in the pair's weight: sqrt(r^T W r), rad.
  double norm(std::size_t k, const Vec3& r) const {
    return std::sqrt(std::max(0.0, r.dot(pairs_[k].W * r)));
  }

  double cost(const std::vector<Vec3>& th, const Mat3& R, const Vec3& b) const {
    double c = 0;
    for (std::size_t k = 0; k < size(); ++k) c += huberRho(norm(k, residual(k, th[k], R, b)), c_);
    return c / double(size());
  }

  /// The bias for a fixed rotation: weighted least squares (IRLS).
  Fit biasFor(const std::vector<Vec3>& th, const Mat3& R) const {
    Fit f{.R = R};
    for (int it = 0; it < kBiasIterations; ++it) {
      // min sum w (u - dt b)^T (R^T W R) (u - dt b), u = theta_imu - R^T theta_cam.
      Vec3 num = Vec3::Zero();
      Mat3 den = Mat3::Zero();
      for (std::size_t k = 0; k < size(); ++k) {
        const double dt = pairs_[k].t_j - pairs_[k].t_i;
        const double w = huberWeight(norm(k, residual(k, th[k], R, f.b)), c_);
        const Mat3 Wi = R.transpose() * pairs_[k].W * R;
        num += w * dt * Wi * (th[k] - R.transpose() * pairs_[k].theta_cam);
        den += w * dt * dt * Wi;
      }
      const Eigen::LDLT<Mat3> solve(den);
      f.b = den.trace() > 0 ? Vec3(solve.solve(num)) : Vec3::Zero();
    }
    f.cost = cost(th, R, f.b);
    return f;
  }

  /// Weighted Kabsch with the bias at zero: the rotation taking theta_imu onto theta_cam.
  Mat3 kabsch(const std::vector<Vec3>& th) const {
    Mat3 H = Mat3::Zero();
    for (std::size_t k = 0; k < size(); ++k) H += th[k] * pairs_[k].theta_cam.transpose();
    const Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 D = Mat3::Identity();
    D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    return svd.matrixV() * D * svd.matrixU().transpose();
  }

  /// Gauss-Newton on (R, b) with Huber weights; `information` receives J^T W J (rotation as a
  /// left camera-frame perturbation, then the bias).
  Fit refine(const std::vector<Vec3>& th, Fit f, Mat6* information = nullptr) const {
    for (int it = 0; it < kGaussNewtonIterations; ++it) {
      Mat6 H = Mat6::Zero();
      Vec6d g = Vec6d::Zero();
      for (std::size_t k = 0; k < size(); ++k) {
        const double dt = pairs_[k].t_j - pairs_[k].t_i;
        const Vec3 Rv = f.R * (th[k] - dt * f.b);
        const Vec3 r = pairs_[k].theta_cam - Rv;
        Eigen::Matrix<double, 3, 6> J;
        J << skew(Rv), dt * f.R;
        const double w = huberWeight(norm(k, r), c_);
        H += w * J.transpose() * pairs_[k].W * J;
        g += w * J.transpose() * pairs_[k].W * r;
      }
      // A tiny damping keeps the unconstrained directions (motion about one axis) still.
      const double damping = 1e-9 * std::max(H.trace(), 1e-30);
      const Vec6d step = -(H + damping * Mat6::Identity()).ldlt().solve(g);
      Fit next{.R = expMap(step.head<3>()).toRotationMatrix() * f.R, .b = f.b + step.tail<3>()};
      next.cost = cost(th, next.R, next.b);
      if (!(next.cost <= f.cost)) break;
      const bool converged = step.norm() < 1e-12;
      f = next;
      if (converged) break;
    }
    if (information) {
      // The information at the final estimate.
      Mat6 H = Mat6::Zero();
      for (std::size_t k = 0; k < size(); ++k) {
        const double dt = pairs_[k].t_j - pairs_[k].t_i;
        const Vec3 Rv = f.R * (th[k] - dt * f.b);
        Eigen::Matrix<double, 3, 6> J;
        J << skew(Rv), dt * f.R;
        H += huberWeight(norm(k, pairs_[k].theta_cam - Rv), c_) * J.transpose() * pairs_[k].W * J;
      }
      *information = H;
    }
    return f;
  }

  /// The best mapping's bias fit, then the free rotation from it and from Kabsch; the better.
  Fit solve(const std::vector<Vec3>& th) const {
    Fit best_mapping;
    for (const Mat3& P : signedAxisPermutations()) {
      Fit f = biasFor(th, P);
      if (f.cost < best_mapping.cost) best_mapping = f;
    }
    const Fit a = refine(th, best_mapping);
    const Fit b = refine(th, biasFor(th, kabsch(th)));
    // The start from the mapping unless the other is clearly better: where the motion leaves a
    // turn free, both fit alike, and the free rotation should stay next to the mapping.
    return b.cost < kOtherStartGain * a.cost ? b : a;
  }

  const PairData& pair(std::size_t k) const { return pairs_[k]; }

 private:
  std::vector<PairData> pairs_;
  const Gyro& gyro_;
  double c_;
};

using detail::fixed;

}  // namespace

Result<ImuToCamera> estimateImuToCamera(const std::vector<ImageRotation>& rotations,
                                        const std::vector<double>& frame_ts, const ImuLog& gyro_log,
                                        const ImuToCameraOptions& o) {
  if (gyro_log.size() < 2) return Failure{"the IMU log has fewer than 2 samples"};
  const Gyro gyro(gyro_log);
  const double reach = o.search_s + (kFineHalfSteps + 1) * o.coarse_step_s;
  std::vector<PairData> usable;
  double max_rotation = 0;
  for (const ImageRotation& r : rotations) {
    UKFPANO_ENSURE(r.i < frame_ts.size() && r.j < frame_ts.size());
    const double ti = frame_ts[r.i], tj = frame_ts[r.j];
    // Only pairs with gyro at every candidate offset: otherwise the cost would favour offsets
    // that keep more pairs inside the log.
    if (!(tj > ti) || ti - reach < gyro.front() || tj + reach > gyro.back()) continue;
    if (gyro.largestGap(ti - reach, tj + reach) > kMaxGyroGapS) continue;
    const Vec3 theta_cam = -logMap(Quat(r.R_j_i));
    max_rotation = std::max(max_rotation, theta_cam.norm());
    usable.push_back({theta_cam, ti, tj, r.weight});
  }
  ImuToCamera out;
  out.pairs = usable.size();
  out.max_rotation_deg = max_rotation / kRad;
  if (usable.size() < o.min_pairs)
    return Failure{"only " + std::to_string(usable.size()) + " frame pairs with an image " +
                   "rotation and gyro samples over the whole offset search range (need " +
                   std::to_string(o.min_pairs) + ")"};
  if (out.max_rotation_deg < o.min_rotation_deg)
    return Failure{"too little motion: the images turn by at most " +
                   fixed(out.max_rotation_deg, 2) + " deg between paired frames (need " +
                   fixed(o.min_rotation_deg, 2) + " deg)"};
  const Problem problem(std::move(usable), gyro, o);

  // Offsets: a coarse scan, a fine one around its best, a parabola.
  const int n_coarse = int(std::floor(2 * o.search_s / o.coarse_step_s + 1e-9)) + 1;
  std::vector<double> coarse(static_cast<std::size_t>(n_coarse));
  for (int k = 0; k < n_coarse; ++k) {
    const auto th = problem.integrate(-o.search_s + k * o.coarse_step_s, Vec3::Zero());
    coarse[std::size_t(k)] = problem.solve(th).cost;
  }
  const std::size_t best_k =
      std::size_t(std::min_element(coarse.begin(), coarse.end()) - coarse.begin());
  const double best_coarse = -o.search_s + double(best_k) * o.coarse_step_s;
  const double epsilon = 0.5 * std::pow(o.noise_floor_deg * kRad, 2);
  double other = std::numeric_limits<double>::max();
  for (int k = 0; k < n_coarse; ++k)
    if (std::abs(-o.search_s + k * o.coarse_step_s - best_coarse) > kUniquenessWindowS)
      other = std::min(other, coarse[std::size_t(k)]);
  out.offset_confidence =
      other < std::numeric_limits<double>::max()
          ? std::clamp(1.0 - (coarse[best_k] + epsilon) / (other + epsilon), 0.0, 1.0)
          : 0.0;
  if (best_k == 0 || best_k + 1 == coarse.size())
    return Failure{"the best clock offset lies at the edge of the search range (+-" +
                   fixed(o.search_s, 2) + " s)"};
  const double half = kFineHalfSteps * o.coarse_step_s;
  const int n_fine = int(std::lround(2 * half / o.fine_step_s)) + 1;
  std::vector<double> fine(static_cast<std::size_t>(n_fine));
  for (int k = 0; k < n_fine; ++k)
    fine[std::size_t(k)] =
        problem.solve(problem.integrate(best_coarse - half + k * o.fine_step_s, Vec3::Zero())).cost;
  out.offset_s = parabolicMinimum(fine, best_coarse - half, o.fine_step_s);

  // The final fit: the gyro integrated again with the bias found, so the bias's first-order
  // term only carries the remaining correction.
  Vec3 bias = Vec3::Zero();
  std::vector<Vec3> th;
  Fit free;
  // free.b is always relative to the bias the gyro was integrated with.
  for (int pass = 0; pass < kBiasPasses; ++pass) {
    if (pass) bias += free.b;
    th = problem.integrate(out.offset_s, bias);
    free = problem.solve(th);
  }
  Mat6 information;
  free = problem.refine(th, free, &information);
  out.R_cam_imu = free.R;
  out.gyro_bias_rad_s = bias + free.b;

  // Covariance of (rotation, bias) from the information, the residual variance floored.
  double sum_sq = 0;
  for (std::size_t k = 0; k < problem.size(); ++k)
    sum_sq += std::pow(problem.norm(k, problem.residual(k, th[k], free.R, free.b)), 2);
  const double n = double(problem.size());
  out.residual_rms_deg = std::sqrt(sum_sq / n) / kRad;
  const double sigma2 =
      std::max(sum_sq / std::max(1.0, 3 * n - 6), std::pow(o.noise_floor_deg * kRad, 2) / 3.0);
  // A weak prior (a rotation is never more uncertain than ~pi, a bias than ~1 rad/s) instead of
  // a pseudo-inverse: a direction the motion leaves free then gets ~pi of variance without
  // leaking it, through round-off in the eigenvectors, into the directions it fixes.
  Vec6d prior;
  prior << Vec3::Constant(1.0 / (kPi * kPi)), Vec3::Constant(1.0 / kPriorBiasRadS2);
  const Mat6 covariance = (information / sigma2 + Mat6(prior.asDiagonal())).inverse();
  const Mat3 C = covariance.topLeftCorner<3, 3>();
  for (int a = 0; a < 3; ++a) {
    out.axis_uncertainty_deg(a) = std::sqrt(std::max(0.0, C.trace() - C(a, a))) / kRad;
    out.constrained[std::size_t(a)] = out.axis_uncertainty_deg(a) < o.constrained_deg;
  }
  if (!out.constrained[0] && !out.constrained[1] && !out.constrained[2])
    return Failure{
        "the motion does not constrain the rotation (every camera axis uncertain by "
        "more than " +
        fixed(o.constrained_deg, 1) + " deg over " + std::to_string(problem.size()) +
        " frame pairs, the largest turning " + fixed(out.max_rotation_deg, 1) +
        " deg: too few pairs, or a turn at a constant rate, which looks the same as a gyro "
        "bias)"};

  // The mappings, each with its own bias, at the offset found.
  std::vector<Fit> scored;
  for (const Mat3& P : signedAxisPermutations()) scored.push_back(problem.biasFor(th, P));
  const auto by_cost = [&](std::size_t a, std::size_t b) {
    return scored[a].cost < scored[b].cost;
  };
  std::vector<std::size_t> order(scored.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), by_cost);
  const Fit& best = scored[order[0]];
  out.mapping = best.R;
  for (int a = 0; a < 3; ++a)
    if (out.constrained[std::size_t(a)])
      out.mapping_angle_deg =
          std::max(out.mapping_angle_deg,
                   std::acos(std::clamp(best.R.row(a).dot(free.R.row(a)), -1.0, 1.0)) / kRad);
  out.mapping_fits = best.cost + epsilon <= o.tie_ratio * (free.cost + epsilon);
  const auto sameOnConstrained = [&](const Mat3& P) {
    for (int a = 0; a < 3; ++a)
      if (out.constrained[std::size_t(a)] && !P.row(a).isApprox(best.R.row(a))) return false;
    return true;
  };
  double runner_up = std::numeric_limits<double>::max();
  bool identity_tied = best.R.isIdentity();
  for (std::size_t k = 1; k < order.size(); ++k) {
    const Fit& f = scored[order[k]];
    if (sameOnConstrained(f.R)) {
      if (f.cost + epsilon <= o.tie_ratio * (best.cost + epsilon)) {
        out.tied.push_back(f.R);
        identity_tied = identity_tied || f.R.isIdentity();
      }
    } else if (f.cost < runner_up) {
      runner_up = f.cost;
      out.runner_up = f.R;
    }
  }
  out.confidence = runner_up < std::numeric_limits<double>::max()
                       ? std::clamp(1.0 - (best.cost + epsilon) / (runner_up + epsilon), 0.0, 1.0)
                       : 0.0;
  out.chosen = !out.mapping_fits ? out.R_cam_imu : identity_tied ? Mat3::Identity() : best.R;
  return out;
}

Result<ImuToCamera> estimateImuToCamera(const FrameStack& frames, const render::CameraModel& camera,
                                        const ImuLog& gyro, const ImuToCameraOptions& o,
                                        const ImageRotationOptions& image) {
  return estimateImuToCamera(measureImageRotations(frames, camera, image), frames.ts, gyro, o);
}

Result<ImuToCamera> estimateImuToCamera(const FrameDigest& frames,
                                        const render::CameraModel& camera, const ImuLog& gyro,
                                        const ImuToCameraOptions& o,
                                        const ImageRotationOptions& image) {
  return estimateImuToCamera(measureImageRotations(frames, camera, image), frames.ts, gyro, o);
}

}  // namespace ukfpano::align
