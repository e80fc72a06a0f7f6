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
#include <cmath>
#include <optional>
#include <span>

namespace ukfpano {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

namespace detail {
/// Below this half-angle (rad) the series of expMap and logMap are exact to double round-off
/// (first omitted term < 1e-18); UKF sigma points and per-sample gyro increments almost always
/// fall here, and the series are several times cheaper than libm's sin/cos/atan2. Inline: the
/// filter calls these tens of times per sample.
inline constexpr double kSeriesLimit = 0.06;
}  // namespace detail

/// Exp: R^3 -> S^3. |d| is the rotation angle in radians; exact to round-off for any |d|,
/// including |d| < 1e-8 (Taylor branch).
inline Quat expMap(const Vec3& d) {
  const double theta = d.norm();
  const double half = 0.5 * theta;
  double c, k;  // cos(theta/2), sin(theta/2)/theta
  if (half < detail::kSeriesLimit) {
    const double x2 = half * half;
    c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0)));
    k = 0.5 * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0))));
  } else {
    c = std::cos(half);
    k = std::sin(half) / theta;
  }
  return Quat(c, k * d.x(), k * d.y(), k * d.z());
}

/// Log: S^3 -> R^3, the inverse of expMap on the shortest arc. Log(q) == Log(-q); the result
/// has norm in [0, pi].
inline Vec3 logMap(const Quat& q_in) {
  // q and -q are the same rotation: pick w >= 0 so the angle is in [0, pi].
  const Quat q = q_in.w() < 0.0 ? Quat(-q_in.w(), -q_in.x(), -q_in.y(), -q_in.z()) : q_in;
  const Vec3 v = q.vec();
  const double n = v.norm();
  const double w = q.w();
  // k = theta / sin(theta/2) = 2 atan2(n, w) / n; for small r = n / w, atan(r) / r by series.
  double k;
  if (n < detail::kSeriesLimit * w) {
    const double r2 = n * n / (w * w);
    k = 2.0 / w *
        (1.0 - r2 * (1.0 / 3 -
                     r2 * (1.0 / 5 - r2 * (1.0 / 7 - r2 * (1.0 / 9 - r2 * (1.0 / 11 - r2 / 13))))));
  } else {
    k = 2.0 * std::atan2(n, w) / n;
  }
  return k * v;
}

/// boxplus(q, d) = q * Exp(d).
inline Quat boxplus(const Quat& q, const Vec3& d) { return q * expMap(d); }

/// boxminus(a, b) = Log(b^-1 a): the body-frame rotation vector that takes b to a.
inline Vec3 boxminus(const Quat& a, const Quat& b) { return logMap(b.conjugate() * a); }

/// Right Jacobian of SO(3) and its inverse (Sola et al. 2018, eqs. 143-146): for small e,
/// Exp(d + e) ~ Exp(d) Exp(Jr(d) e) and Log(Exp(d) Exp(e)) ~ d + Jr(d)^-1 e. They move a
/// covariance from the tangent space at one mean to that at another (the RTS smoother).
/// Valid for |d| < pi; a Taylor branch for |d| < 0.06 rad.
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
