#include "ukfpano/filter/quaternion.hpp"

#include <cmath>
#include <numbers>

#include "ukfpano/core/ensure.hpp"

namespace ukfpano {

namespace {
/// Below this half-angle (rad) the series below are exact to double round-off (first omitted
/// term < 1e-18); UKF sigma points and per-sample gyro increments almost always fall here,
/// and the series are several times cheaper than libm's sin/cos/atan2.
constexpr double kSeriesLimit = 0.06;
}  // namespace

Quat expMap(const Vec3& d) {
  const double theta = d.norm();
  const double half = 0.5 * theta;
  double c, k;  // cos(theta/2), sin(theta/2)/theta
  if (half < kSeriesLimit) {
    const double x2 = half * half;
    c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0)));
    k = 0.5 * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0))));
  } else {
    c = std::cos(half);
    k = std::sin(half) / theta;
  }
  return Quat(c, k * d.x(), k * d.y(), k * d.z());
}

Vec3 logMap(const Quat& q_in) {
  // q and -q are the same rotation: pick w >= 0 so the angle is in [0, pi].
  const Quat q = q_in.w() < 0.0 ? Quat(-q_in.w(), -q_in.x(), -q_in.y(), -q_in.z()) : q_in;
  const Vec3 v = q.vec();
  const double n = v.norm();
  const double w = q.w();
  // k = theta / sin(theta/2) = 2 atan2(n, w) / n; for small r = n / w, atan(r) / r by series.
  double k;
  if (n < kSeriesLimit * w) {
    const double r2 = n * n / (w * w);
    k = 2.0 / w *
        (1.0 - r2 * (1.0 / 3 -
                     r2 * (1.0 / 5 - r2 * (1.0 / 7 - r2 * (1.0 / 9 - r2 * (1.0 / 11 - r2 / 13))))));
  } else {
    k = 2.0 * std::atan2(n, w) / n;
  }
  return k * v;
}

Quat boxplus(const Quat& q, const Vec3& d) { return q * expMap(d); }

Vec3 boxminus(const Quat& a, const Quat& b) { return logMap(b.conjugate() * a); }

namespace {
Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}
/// Below this angle (rad) the second-order Taylor coefficients are exact to round-off.
constexpr double kJacobianSeriesLimit = 1e-4;
}  // namespace

Mat3 rightJacobian(const Vec3& d) {
  const double theta = d.norm();
  const Mat3 S = skew(d);
  if (theta < kJacobianSeriesLimit) return Mat3::Identity() - 0.5 * S + S * S / 6.0;
  const double t2 = theta * theta;
  return Mat3::Identity() - (1.0 - std::cos(theta)) / t2 * S +
         (theta - std::sin(theta)) / (t2 * theta) * S * S;
}

Mat3 rightJacobianInverse(const Vec3& d) {
  const double theta = d.norm();
  const Mat3 S = skew(d);
  if (theta < kJacobianSeriesLimit) return Mat3::Identity() + 0.5 * S + S * S / 12.0;
  const double t2 = theta * theta;
  return Mat3::Identity() + 0.5 * S +
         (1.0 / t2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta))) * S * S;
}

double angleBetween(const Quat& a, const Quat& b) {
  // atan2 of the relative rotation keeps full precision for tiny angles, where acos(dot) loses
  // half the digits (1e-8 rad resolution).
  const Quat d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

Quat slerp(const Quat& a, const Quat& b, double s) {
  const Quat b_near = a.dot(b) < 0.0 ? Quat(-b.w(), -b.x(), -b.y(), -b.z()) : b;
  return boxplus(a, s * boxminus(b_near, a));
}

std::optional<Quat> iterativeMean(std::span<const Quat> qs, std::span<const double> weights,
                                  const Quat& initial, const MeanOptions& options) {
  UKFPANO_ENSURE(qs.size() == weights.size() && !qs.empty());
  Quat mean = initial.normalized();
  for (int it = 0; it < options.max_iterations; ++it) {
    Vec3 step = Vec3::Zero();
    for (std::size_t i = 0; i < qs.size(); ++i) step += weights[i] * boxminus(qs[i], mean);
    mean = boxplus(mean, step).normalized();
    if (step.norm() < options.tolerance_rad) return mean;
  }
  return std::nullopt;
}

Vec3 rollPitchYaw(const Quat& q) {
  const Mat3 R = q.normalized().toRotationMatrix();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

Quat fromRollPitchYaw(double roll, double pitch, double yaw) {
  return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
              Eigen::AngleAxisd(roll, Vec3::UnitX()));
}

double wrapAngle(double a) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  a = std::fmod(a, two_pi);
  if (a <= -std::numbers::pi) a += two_pi;
  if (a > std::numbers::pi) a -= two_pi;
  return a;
}

}  // namespace ukfpano
