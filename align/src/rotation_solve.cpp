#include "rotation_solve.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>

namespace ukfpano::align::detail {
namespace {

struct RayResidual {
  Eigen::Vector3d u, v;
  double focal_px;
  template <typename T>
  bool operator()(const T* d_i, const T* d_j, T* r) const {
    const T u_t[3] = {T(u.x()), T(u.y()), T(u.z())};
    const T v_t[3] = {T(v.x()), T(v.y()), T(v.z())};
    T ru[3], rv[3];
    ceres::AngleAxisRotatePoint(d_i, u_t, ru);
    ceres::AngleAxisRotatePoint(d_j, v_t, rv);
    for (int k = 0; k < 3; ++k) r[k] = T(focal_px) * (ru[k] - rv[k]);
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

double rayRms(const SolveInput& in, const std::vector<Eigen::Vector3d>& d) {
  if (in.matches.empty()) return 0;
  double s = 0;
  for (const RayMatch& m : in.matches) {
    double r[3];
    RayResidual{m.u, m.v, in.focal_px}(d[m.i].data(), d[m.j].data(), r);
    s += r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  }
  return std::sqrt(s / double(in.matches.size()));
}

}  // namespace

Result<SolveOutput> solveCorrections(const SolveInput& in) {
  SolveOutput out;
  out.d.assign(in.frames, Eigen::Vector3d::Zero());
  out.rms_px_before = rayRms(in, out.d);
  ceres::Problem::Options po;
  // The loss functions are shared by many blocks: the problem must not delete them per block.
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::HuberLoss ray_loss(in.ray_huber_px);
  ceres::HuberLoss relative_loss(in.relative_huber_sigmas);
  for (const RayMatch& m : in.matches)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RayResidual, 3, 3, 3>(
                                 new RayResidual{m.u, m.v, m.weight * in.focal_px}),
                             &ray_loss, out.d[m.i].data(), out.d[m.j].data());
  for (const RelativePrior& p : in.relative)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RelativeResidual, 3, 3, 3>(
                                 new RelativeResidual{1.0 / p.sigma_rad}),
                             &relative_loss, out.d[p.i].data(), out.d[p.j].data());
  for (Eigen::Vector3d& d : out.d)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AbsoluteResidual, 3, 3>(
                                 new AbsoluteResidual{1.0 / in.absolute_sigma_rad}),
                             nullptr, d.data());

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = in.max_iterations;
  so.num_threads = int(std::max(1u, in.threads));
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) return Failure{"registration solve failed: " + summary.message};
  out.iterations = int(summary.iterations.size()) - 1;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.rms_px_after = rayRms(in, out.d);
  return out;
}

}  // namespace ukfpano::align::detail
