#include "ukfpano/filter/evaluation.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/filter/interpolation.hpp"

namespace ukfpano {
namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;
}

Quat rotateHeading(const Quat& q, double yaw) {
  return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())) * q;
}

std::optional<Metrics> evaluate(const RotationLog& estimate, const RotationLog& vicon,
                                const EvaluationOptions& o) {
  if (estimate.size() == 0) return std::nullopt;
  double sin_sum = 0, cos_sum = 0;
  const double t_end_heading =
      o.heading_window_s > 0.0 ? estimate.t.front() + o.heading_window_s : estimate.t.back();
  for (std::size_t i = 0; i < vicon.size(); ++i) {
    if (!vicon.valid[i]) continue;
    const double t = vicon.t[i] - o.vicon_lag_s;
    if (t > t_end_heading) break;
    const auto q = interpolateRotation(estimate, t, o.max_gap_s);
    if (!q) continue;
    // Relative heading from the rotation between the two, projected on world z.
    const Quat d = vicon.q_world_body[i] * q->conjugate();
    const double yaw = 2.0 * std::atan2(d.z(), d.w());
    sin_sum += std::sin(yaw);
    cos_sum += std::cos(yaw);
  }
  const double heading = sin_sum == 0.0 && cos_sum == 0.0 ? 0.0 : std::atan2(sin_sum, cos_sum);

  Metrics m;
  m.heading_offset_deg = heading * kDeg;
  double sum = 0, sum_sq = 0, roll_sq = 0, pitch_sq = 0, yaw_sq = 0;
  double tilt_sum = 0, tilt_sq = 0, heading_sum = 0, heading_sq = 0;
  for (std::size_t i = 0; i < vicon.size(); ++i) {
    const auto q = vicon.valid[i]
                       ? interpolateRotation(estimate, vicon.t[i] - o.vicon_lag_s, o.max_gap_s)
                       : std::nullopt;
    if (!q) {
      ++m.frames_skipped;
      continue;
    }
    const Quat est = rotateHeading(*q, heading);
    const double e = angleBetween(est, vicon.q_world_body[i]) * kDeg;
    sum += e;
    sum_sq += e * e;
    m.geodesic_max_deg = std::max(m.geodesic_max_deg, e);
    // Swing-twist of the world-frame error about z: the swing is the angle between the up
    // directions, the twist the heading error.
    const Vec3 up_est = est.conjugate() * Vec3::UnitZ();
    const Vec3 up_true = vicon.q_world_body[i].conjugate() * Vec3::UnitZ();
    const double tilt = std::atan2(up_est.cross(up_true).norm(), up_est.dot(up_true)) * kDeg;
    const Quat err = est * vicon.q_world_body[i].conjugate();
    const double heading_err = std::abs(wrapAngle(2.0 * std::atan2(err.z(), err.w()))) * kDeg;
    tilt_sum += tilt;
    tilt_sq += tilt * tilt;
    heading_sum += heading_err;
    heading_sq += heading_err * heading_err;
    const Vec3 a = rollPitchYaw(est);
    const Vec3 b = rollPitchYaw(vicon.q_world_body[i]);
    pitch_sq += std::pow(wrapAngle(a[1] - b[1]) * kDeg, 2);
    ++m.frames_evaluated;
    if (std::abs(b[1]) * kDeg > o.gimbal_pitch_limit_deg) {
      ++m.gimbal_frames;
      continue;
    }
    roll_sq += std::pow(wrapAngle(a[0] - b[0]) * kDeg, 2);
    yaw_sq += std::pow(wrapAngle(a[2] - b[2]) * kDeg, 2);
  }
  if (m.frames_evaluated == 0) return std::nullopt;
  const double n = static_cast<double>(m.frames_evaluated);
  m.geodesic_mean_deg = sum / n;
  m.geodesic_rms_deg = std::sqrt(sum_sq / n);
  m.tilt_mean_deg = tilt_sum / n;
  m.tilt_rms_deg = std::sqrt(tilt_sq / n);
  m.heading_mean_deg = heading_sum / n;
  m.heading_rms_deg = std::sqrt(heading_sq / n);
  const double n_euler = std::max(1.0, n - static_cast<double>(m.gimbal_frames));
  m.roll_rms_deg = std::sqrt(roll_sq / n_euler);
  m.pitch_rms_deg = std::sqrt(pitch_sq / n);
  m.yaw_rms_deg = std::sqrt(yaw_sq / n_euler);
  return m;
}

GaugeFreeErrors gaugeFreeErrors(std::span<const Quat> estimate, std::span<const Quat> truth) {
  UKFPANO_ENSURE(estimate.size() == truth.size() && !estimate.empty());
  Mat3 M = Mat3::Zero();
  for (std::size_t k = 0; k < estimate.size(); ++k)
    M += estimate[k].toRotationMatrix() * truth[k].toRotationMatrix().transpose();
  // G = argmax tr(G^T M) over SO(3): the polar factor of M.
  const Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  GaugeFreeErrors e;
  e.q_estimate_truth = Quat(Mat3(svd.matrixU() * D * svd.matrixV().transpose())).normalized();
  for (std::size_t k = 0; k < estimate.size(); ++k) {
    const double d = angleBetween(estimate[k], e.q_estimate_truth * truth[k]) * kDeg;
    e.error_deg.push_back(d);
    e.mean_deg += d;
    e.max_deg = std::max(e.max_deg, d);
  }
  e.mean_deg /= double(estimate.size());
  return e;
}

}  // namespace ukfpano
