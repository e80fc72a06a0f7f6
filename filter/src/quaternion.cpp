#include "ukfpano/filter/quaternion.hpp"

#include <cmath>
#include <numbers>

#include "ukfpano/core/ensure.hpp"

namespace ukfpano {

namespace {
Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}
/// Below this angle (rad) the series of the Jacobians' coefficients, to theta^6, are exact to
/// double round-off (first omitted term < 5e-17); the smoother's tangent transports fall here.
constexpr double kJacobianSeriesLimit = 0.06;
}  // namespace

Mat3 rightJacobian(const Vec3& d) {
  const double theta = d.norm();
  const Mat3 S = skew(d);
  const double t2 = theta * theta;
  double a, b;  // (1 - cos theta) / theta^2, (theta - sin theta) / theta^3
  if (theta < kJacobianSeriesLimit) {
    a = 0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0));
    b = 1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0));
  } else {
    a = (1.0 - std::cos(theta)) / t2;
    b = (theta - std::sin(theta)) / (t2 * theta);
  }
  return Mat3::Identity() - a * S + b * S * S;
}

Mat3 rightJacobianInverse(const Vec3& d) {
  const double theta = d.norm();
  const Mat3 S = skew(d);
  const double t2 = theta * theta;
  // 1 / theta^2 - (1 + cos theta) / (2 theta sin theta) = 1/12 + t2/720 + t2^2/30240 + ...
  const double c = theta < kJacobianSeriesLimit
                       ? 1.0 / 12.0 + t2 / 720.0 * (1.0 + t2 / 42.0 * (1.0 + t2 / 40.0))
                       : 1.0 / t2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Mat3::Identity() + 0.5 * S + c * S * S;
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
