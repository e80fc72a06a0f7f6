#include "rotation_solve.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <limits>
#include <span>

#include "ukfpano/core/ensure.hpp"

namespace ukfpano::align::detail {
namespace {

/// A pair's matches as one residual block over the corrections of its two frames
/// (pairRayResiduals). A block per pair, not per match: the rotations and their Jacobians are
/// computed once a pair, and Ceres's cost per block is paid once a pair.
class PairRayCost final : public ceres::CostFunction {
 public:
  /// `matches` outlives the cost (the solve).
  PairRayCost(std::span<const RayMatch> matches, double focal_px, double huber_px)
      : matches_(matches), focal_px_(focal_px), huber_px_(huber_px) {
    set_num_residuals(int(3 * matches_.size()));
    *mutable_parameter_block_sizes() = {3, 3};
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    pairRayResiduals(matches_, parameters[0], parameters[1], focal_px_, huber_px_, residuals,
                     jacobians);
    return true;
  }

 private:
  std::span<const RayMatch> matches_;
  double focal_px_, huber_px_;
};

/// The symmetric transfer error of a match in pixels, through the lens (focal f, k1) being
/// solved for: each keypoint unprojected, turned into the other frame by the two frames'
/// rotations Exp(d) R0 and projected there, minus the keypoint seen there; both 2-vectors
/// times w / sqrt(2), so a match weighs as much as one chord of the fixed-lens solve. Pixels,
/// not chords: a chord's noise scales with 1 / f (the angle a pixel subtends), so a chord cost
/// rewards a focal length that shrinks it (measured +0.29 % on the fisheye test with a constant
/// chord scale, -0.16 % on the radtan one with the chord times f).
struct LensTransferResidual {
  Eigen::Matrix3d R0_i, R0_j;
  Eigen::Vector2d px_i, px_j;
  double weight;
  LensFamily family;
  double cx, cy;

  /// Camera-frame ray c of frame `to` for camera-frame ray c_from of frame `from`.
  template <typename T>
  static void transfer(const Eigen::Matrix3d& R0_from, const T* d_from,
                       const Eigen::Matrix3d& R0_to, const T* d_to, const T* c_from, T* c_to) {
    T u[3], w[3], minus_d_to[3] = {-d_to[0], -d_to[1], -d_to[2]};
    for (int k = 0; k < 3; ++k)
      u[k] = T(R0_from(k, 0)) * c_from[0] + T(R0_from(k, 1)) * c_from[1] +
             T(R0_from(k, 2)) * c_from[2];
    T world[3];
    ceres::AngleAxisRotatePoint(d_from, u, world);
    ceres::AngleAxisRotatePoint(minus_d_to, world, w);
    for (int k = 0; k < 3; ++k)
      c_to[k] = T(R0_to(0, k)) * w[0] + T(R0_to(1, k)) * w[1] + T(R0_to(2, k)) * w[2];
  }

  template <typename T>
  bool operator()(const T* d_i, const T* d_j, const T* lens, T* r) const {
    T a[3], b[3], a_in_j[3], b_in_i[3], uv_j[2], uv_i[2];
    unitRay(family, lens[0], lens[1], cx, cy, px_i.x(), px_i.y(), a);
    unitRay(family, lens[0], lens[1], cx, cy, px_j.x(), px_j.y(), b);
    transfer(R0_i, d_i, R0_j, d_j, a, a_in_j);
    transfer(R0_j, d_j, R0_i, d_i, b, b_in_i);
    if (!projectDirection(family, lens[0], lens[1], cx, cy, a_in_j, uv_j) ||
        !projectDirection(family, lens[0], lens[1], cx, cy, b_in_i, uv_i))
      return false;
    const T s(weight * std::sqrt(0.5));
    r[0] = s * (uv_j[0] - T(px_j.x()));
    r[1] = s * (uv_j[1] - T(px_j.y()));
    r[2] = s * (uv_i[0] - T(px_i.x()));
    r[3] = s * (uv_i[1] - T(px_i.y()));
    return true;
  }
};

struct RelativeResidual {
  double inv_sigma;
  template <typename T>
  bool operator()(const T* d_i, const T* d_j, T* r) const {
    const T minus_d_i[3] = {-d_i[0], -d_i[1], -d_i[2]};
    T qi[4], qj[4], q[4];
    ceres::AngleAxisToQuaternion(minus_d_i, qi);
    ceres::AngleAxisToQuaternion(d_j, qj);
    ceres::QuaternionProduct(qi, qj, q);
    ceres::QuaternionToAngleAxis(q, r);
    for (int k = 0; k < 3; ++k) r[k] *= T(inv_sigma);
    return true;
  }
};

struct AbsoluteResidual {
  double inv_sigma;
  template <typename T>
  bool operator()(const T* d, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = d[k] * T(inv_sigma);
    return true;
  }
};

double rayRms(const SolveInput& in, const SolveOutput& out) {
  if (in.matches.empty()) return 0;
  double s = 0;
  for (const RayMatch& m : in.matches) s += std::pow(residualPx(in, out, m), 2);
  return std::sqrt(s / double(in.matches.size()));
}

/// Kinds of a lens block's bounds: the focal within this factor of the start, |k1| below this.
constexpr double kFocalBoundFactor = 4.0;
constexpr double kMaxAbsK1 = 1.0;

/// The solve's problem over the corrections `d` (and `lens` when self-calibrating) with the
/// loss functions its blocks share; the self-calibrating ray loss scaled by ray_loss_scale.
struct SolveProblem {
  ceres::HuberLoss relative_loss;
  ceres::ScaledLoss lens_ray_loss;
  ceres::Problem problem;

  static ceres::Problem::Options options() {
    ceres::Problem::Options po;
    // The loss functions are shared by many blocks: the problem must not delete them per block.
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return po;
  }

  SolveProblem(const SolveInput& in, std::vector<Eigen::Vector3d>& d, double* lens,
               double ray_loss_scale)
      : relative_loss(in.relative_huber_sigmas),
        lens_ray_loss(new ceres::HuberLoss(in.ray_huber_px), ray_loss_scale, ceres::TAKE_OWNERSHIP),
        problem(options()) {
    if (in.lens) {
      for (const RayMatch& m : in.matches)
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<LensTransferResidual, 4, 3, 3, 2>(
                new LensTransferResidual{in.R0[m.i], in.R0[m.j], m.px_i, m.px_j, m.weight,
                                         in.lens->family, in.lens->cx, in.lens->cy}),
            &lens_ray_loss, d[m.i].data(), d[m.j].data(), lens);
    } else {
      // The matches of a pair are contiguous (registration gathers them pair by pair).
      const std::span<const RayMatch> all(in.matches);
      for (std::size_t begin = 0, end = 0; begin < all.size(); begin = end) {
        const RayMatch& m = all[begin];
        for (end = begin + 1; end < all.size() && all[end].i == m.i && all[end].j == m.j; ++end) {
        }
        problem.AddResidualBlock(
            new PairRayCost(all.subspan(begin, end - begin), in.focal_px, in.ray_huber_px), nullptr,
            d[m.i].data(), d[m.j].data());
      }
    }
    if (in.lens && in.hold_lens && problem.HasParameterBlock(lens)) {
      problem.SetParameterBlockConstant(lens);
    } else if (in.lens && problem.HasParameterBlock(lens)) {
      problem.SetParameterLowerBound(lens, 0, in.lens->focal_px / kFocalBoundFactor);
      problem.SetParameterUpperBound(lens, 0, in.lens->focal_px * kFocalBoundFactor);
      problem.SetParameterLowerBound(lens, 1, -kMaxAbsK1);
      problem.SetParameterUpperBound(lens, 1, kMaxAbsK1);
    }
    for (const RelativePrior& p : in.relative)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RelativeResidual, 3, 3, 3>(
                                   new RelativeResidual{1.0 / p.sigma_rad}),
                               &relative_loss, d[p.i].data(), d[p.j].data());
    for (Eigen::Vector3d& dk : d)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AbsoluteResidual, 3, 3>(
                                   new AbsoluteResidual{1.0 / in.absolute_sigma_rad}),
                               nullptr, dk.data());
  }
};

}  // namespace

double residualPx(const SolveInput& in, const SolveOutput& out, const RayMatch& m) {
  if (in.lens) {
    const LensIntrinsics& l = out.lens ? *out.lens : *in.lens;
    const double lens[2] = {l.focal_px, l.k1};
    double r[4];
    if (!LensTransferResidual{in.R0[m.i], in.R0[m.j], m.px_i, m.px_j, 1.0, l.family, l.cx, l.cy}(
            out.d[m.i].data(), out.d[m.j].data(), lens, r))
      return std::numeric_limits<double>::infinity();
    return std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  }
  RayMatch unweighted = m;
  unweighted.weight = 1.0;
  double r[3];
  pairRayResiduals({&unweighted, 1}, out.d[m.i].data(), out.d[m.j].data(), in.focal_px,
                   std::numeric_limits<double>::infinity(), r, nullptr);
  return std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
}

Result<SolveOutput> solveCorrections(const SolveInput& in) {
  SolveOutput out;
  out.d.assign(in.frames, Eigen::Vector3d::Zero());
  out.rms_px_before = rayRms(in, out);
  double lens[2] = {in.lens ? in.lens->focal_px : 0.0, in.lens ? in.lens->k1 : 0.0};
  SolveProblem p(in, out.d, lens, 1.0);

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = in.max_iterations;
  so.num_threads = int(std::max(1u, in.threads));
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &p.problem, &summary);
  if (!summary.IsSolutionUsable()) return Failure{"registration solve failed: " + summary.message};
  out.iterations = int(summary.iterations.size()) - 1;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  if (in.lens) {
    out.lens = *in.lens;
    out.lens->focal_px = lens[0];
    out.lens->k1 = lens[1];
  }
  out.rms_px_after = rayRms(in, out);
  return out;
}

std::optional<Eigen::Matrix2d> lensCovariance(const SolveInput& in, const SolveOutput& out) {
  UKFPANO_ENSURE(in.lens && out.lens && out.d.size() == in.frames);
  if (in.matches.empty() || in.hold_lens) return std::nullopt;
  // The scatter of the pixel residuals per component (four per match).
  double weighted = 0;
  for (const RayMatch& m : in.matches) weighted += std::pow(m.weight * residualPx(in, out, m), 2);
  const double sigma2_px = weighted / (4.0 * double(in.matches.size()));
  if (!(sigma2_px > 0) || !std::isfinite(sigma2_px)) return std::nullopt;
  std::vector<Eigen::Vector3d> d = out.d;
  double lens[2] = {out.lens->focal_px, out.lens->k1};
  SolveProblem p(in, d, lens, 1.0 / sigma2_px);
  ceres::Covariance::Options co;
  co.num_threads = int(std::max(1u, in.threads));
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> blocks = {{lens, lens}};
  if (!covariance.Compute(blocks, &p.problem)) return std::nullopt;
  Eigen::Matrix<double, 2, 2, Eigen::RowMajor> c;
  if (!covariance.GetCovarianceBlock(lens, lens, c.data())) return std::nullopt;
  return Eigen::Matrix2d(c);
}

}  // namespace ukfpano::align::detail
