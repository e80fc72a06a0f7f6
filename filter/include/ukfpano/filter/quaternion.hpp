#pragma once
/// Rotation algebra on unit quaternions.
///
/// Convention: **Hamilton** quaternions (Eigen::Quaterniond, w + xi + yj + zk, ij = k), active
/// rotations, frames in names: `q_world_body` rotates body-frame vectors into the world frame,
/// v_world = q_world_body * v_body. Tangent vectors are rotation vectors (axis * angle, rad)
/// in the *body* (right) frame: boxplus(q, d) = q * Exp(d), boxminus(a, b) = Log(b^-1 a)
/// (Sola et al. 2018, "A micro Lie theory", eqs. 25-28).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <span>

namespace ukfpano {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// Exp: R^3 -> S^3. |d| is the rotation angle in radians; exact to round-off for any |d|,
/// including |d| < 1e-8 (Taylor branch).
Quat expMap(const Vec3& d);

/// Log: S^3 -> R^3, the inverse of expMap on the shortest arc. Log(q) == Log(-q); the result
/// has norm in [0, pi].
Vec3 logMap(const Quat& q);

/// boxplus(q, d) = q * Exp(d).
Quat boxplus(const Quat& q, const Vec3& d);

/// boxminus(a, b) = Log(b^-1 a): the body-frame rotation vector that takes b to a.
Vec3 boxminus(const Quat& a, const Quat& b);

/// Right Jacobian of SO(3) and its inverse (Sola et al. 2018, eqs. 143-146): for small e,
/// Exp(d + e) ~ Exp(d) Exp(Jr(d) e) and Log(Exp(d) Exp(e)) ~ d + Jr(d)^-1 e. They move a
/// covariance from the tangent space at one mean to that at another (the RTS smoother).
/// Valid for |d| < pi; a Taylor branch for |d| < 1e-4 rad.
Mat3 rightJacobian(const Vec3& d);
Mat3 rightJacobianInverse(const Vec3& d);

/// Geodesic distance in radians, in [0, pi]; invariant to the sign of either quaternion.
double angleBetween(const Quat& a, const Quat& b);

/// Shortest-arc spherical interpolation, s in [0, 1].
Quat slerp(const Quat& a, const Quat& b, double s);

struct MeanOptions {
  double tolerance_rad = 1e-10;  ///< stop when the mean's update is smaller than this
  int max_iterations = 50;
};

/// Weighted intrinsic (Karcher) mean by gradient descent in the tangent space at the current
/// estimate (Kraft 2003, sec. 3.4; the mean is never formed by adding quaternions). Weights
/// must sum to 1. Returns nullopt if it does not converge, e.g. for a set spread over more than
/// a hemisphere where the mean is not unique.
std::optional<Quat> iterativeMean(std::span<const Quat> qs, std::span<const double> weights,
                                  const Quat& initial, const MeanOptions& options = {});

/// Roll, pitch, yaw (rad) of q_world_body for the z-y-x (yaw, pitch, roll) Euler sequence:
/// R = Rz(yaw) Ry(pitch) Rx(roll). Pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi].
Vec3 rollPitchYaw(const Quat& q_world_body);
Quat fromRollPitchYaw(double roll, double pitch, double yaw);

/// Wraps an angle to (-pi, pi].
double wrapAngle(double a);

}  // namespace ukfpano
