#include "ukfpano/align/detail/ray_residuals.hpp"

#include "ukfpano/align/detail/huber_scaling.hpp"
#include "ukfpano/filter/quaternion.hpp"

namespace ukfpano::align::detail {

void pairRayResiduals(std::span<const RayMatch> matches, const double* d_i, const double* d_j,
                      double focal_px, double huber_px, double* residuals,
                      double* const* jacobians) {
  // Once a pair, not once a match: the rotations and, when asked for, their left Jacobians.
  const Vec3 di(d_i[0], d_i[1], d_i[2]), dj(d_j[0], d_j[1], d_j[2]);
  const Mat3 R_i = expMap(di).toRotationMatrix(), R_j = expMap(dj).toRotationMatrix();
  const Mat3 Jl_i = jacobians ? Mat3(rightJacobian(di).transpose()) : Mat3::Identity();
  const Mat3 Jl_j = jacobians ? Mat3(rightJacobian(dj).transpose()) : Mat3::Identity();
  for (std::size_t k = 0; k < matches.size(); ++k) {
    const RayMatch& m = matches[k];
    const double wf = m.weight * focal_px;
    const Vec3 a = R_i * m.u, b = R_j * m.v;
    double* r = residuals + 3 * k;
    const Vec3 unscaled = wf * (a - b);
    for (int c = 0; c < 3; ++c) r[c] = unscaled[c];
    const HuberScaling h(unscaled.squaredNorm(), huber_px);
    if (jacobians)
      for (int side = 0; side < 2; ++side) {
        if (!jacobians[side]) continue;
        const Vec3& x = side == 0 ? a : b;
        const Mat3& Jl = side == 0 ? Jl_i : Jl_j;
        const double sign = side == 0 ? -wf : wf;
        // [x]x Jl, a column at a time.
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> J(jacobians[side] + 9 * k);
        for (int q = 0; q < 3; ++q) J.col(q) = sign * x.cross(Jl.col(q));
        h.scaleJacobian<3>(r, J.data(), 3);
      }
    h.scaleResiduals<3>(r);
  }
}

}  // namespace ukfpano::align::detail
