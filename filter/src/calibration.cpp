#include "ukfpano/filter/calibration.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/filter/detail/shipped_calibration.hpp"
#include "ukfpano/filter/interpolation.hpp"

namespace ukfpano {
namespace {

constexpr double kVrefMv = 3300.0;
constexpr double kFullScale = 1023.0;
constexpr double kAccelMvPerG = 330.0;
constexpr double kGyroMvPerDegS = 3.33;
constexpr double kMaxViconGapS = 0.05;
constexpr int kGyroWindowSamples = 8;

Vec3 accelCounts(const Vec6& c) { return c.head<3>(); }
Vec3 gyroCounts(const Vec6& c) { return c.tail<3>(); }

/// Angular speed (rad/s) of a rotation log at its frames, by central differences over valid
/// neighbours; NaN where undefined.
std::vector<double> viconAngularSpeed(const RotationLog& v) {
  std::vector<double> speed(v.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 1; i + 1 < v.size(); ++i) {
    if (!v.valid[i - 1] || !v.valid[i + 1]) continue;
    const double dt = v.t[i + 1] - v.t[i - 1];
    if (dt <= 0.0 || dt > kMaxViconGapS) continue;
    speed[i] = angleBetween(v.q_world_body[i - 1], v.q_world_body[i + 1]) / dt;
  }
  return speed;
}

/// Linear interpolation of the sorted series (t, y), by a cursor: queries that move in small
/// steps (a sorted grid shifted by a lag) cost O(1) each instead of a binary search. The
/// cursor `hi` ends as the first index with t[hi] > at, as std::upper_bound would give.
class SeriesInterpolator {
 public:
  SeriesInterpolator(const std::vector<double>& t, const std::vector<double>& y) : t_(t), y_(y) {}
  double operator()(double at) {
    if (at < t_.front() || at > t_.back()) return std::numeric_limits<double>::quiet_NaN();
    while (hi_ < t_.size() && t_[hi_] <= at) ++hi_;
    while (hi_ > 0 && t_[hi_ - 1] > at) --hi_;
    if (hi_ == t_.size()) return y_.back();
    if (hi_ == 0) return y_.front();
    const double s = (at - t_[hi_ - 1]) / (t_[hi_] - t_[hi_ - 1]);
    return (1.0 - s) * y_[hi_ - 1] + s * y_[hi_];
  }

 private:
  const std::vector<double>& t_;
  const std::vector<double>& y_;
  std::size_t hi_ = 0;
};

double correlationAt(const std::vector<double>& grid_t, const std::vector<double>& gyro_speed,
                     const std::vector<double>& vicon_t, const std::vector<double>& vicon_speed,
                     double lag) {
  SeriesInterpolator vicon_at(vicon_t, vicon_speed);
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < grid_t.size(); ++i) {
    const double b = vicon_at(grid_t[i] + lag);
    const double a = gyro_speed[i];
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    sa += a;
    sb += b;
    saa += a * a;
    sbb += b * b;
    sab += a * b;
    ++n;
  }
  if (n < 100) return -1.0;
  const double dn = static_cast<double>(n);
  const double cov = sab / dn - sa * sb / (dn * dn);
  const double va = saa / dn - sa * sa / (dn * dn);
  const double vb = sbb / dn - sb * sb / (dn * dn);
  return va > 0 && vb > 0 ? cov / std::sqrt(va * vb) : -1.0;
}

struct GyroRow {
  Vec3 sum_counts_dt;  // sum (counts - b) dt, count*s
  Vec3 rotation;       // rad, body frame
};

std::vector<GyroRow> gyroRows(const TrainingSet& set, const PreparedImu& prep, double lag) {
  std::vector<GyroRow> rows;
  const RawImuLog& raw = set.imu;
  for (std::size_t i = 0; i + kGyroWindowSamples < raw.size(); i += kGyroWindowSamples / 2) {
    const std::size_t j = i + kGyroWindowSamples;
    const auto qa = interpolateRotation(set.vicon, raw.t[i] + lag, kMaxViconGapS);
    const auto qb = interpolateRotation(set.vicon, raw.t[j] + lag, kMaxViconGapS);
    if (!qa || !qb) continue;
    GyroRow row{Vec3::Zero(), boxminus(*qb, *qa)};
    bool faulty = (prep.fault_mask[i] >> kWx) != 0;
    // The trapezoid rule on the rate samples, as the filter integrates them.
    for (std::size_t k = i + 1; k <= j; ++k) {
      faulty |= (prep.fault_mask[k] >> kWx) != 0;
      const Vec3 mean_counts = 0.5 * (gyroCounts(raw.counts[k - 1]) + gyroCounts(raw.counts[k]));
      row.sum_counts_dt += (mean_counts - prep.gyro_bias_counts) * (raw.t[k] - raw.t[k - 1]);
    }
    if (!faulty && row.rotation.norm() < 0.6) rows.push_back(row);
  }
  return rows;
}

/// Solves rotation = G * sum_counts_dt for G by least squares, dropping rows whose residual
/// exceeds 4 x RMS once.
Mat3 fitGyroMatrix(const std::vector<GyroRow>& rows, double* residual_rms) {
  UKFPANO_ENSURE(rows.size() >= 9);
  std::vector<bool> use(rows.size(), true);
  Mat3 G = Mat3::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    Mat3 StS = Mat3::Zero();
    Mat3 StR = Mat3::Zero();
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (!use[i]) continue;
      StS += rows[i].sum_counts_dt * rows[i].sum_counts_dt.transpose();
      StR += rows[i].sum_counts_dt * rows[i].rotation.transpose();
    }
    G = StS.ldlt().solve(StR).transpose();
    double ss = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (!use[i]) continue;
      ss += (G * rows[i].sum_counts_dt - rows[i].rotation).squaredNorm();
      ++n;
    }
    const double rms = std::sqrt(ss / static_cast<double>(std::max<std::size_t>(n, 1)));
    if (residual_rms) *residual_rms = rms;
    for (std::size_t i = 0; i < rows.size(); ++i)
      use[i] = (G * rows[i].sum_counts_dt - rows[i].rotation).norm() < 4.0 * rms;
  }
  return G;
}

struct AccelRow {
  Vec3 counts;
  Vec3 up_body;  // R^T e_z
};

std::vector<AccelRow> accelRows(const TrainingSet& set, const PreparedImu& prep, double lag) {
  std::vector<AccelRow> rows;
  const RawImuLog& raw = set.imu;
  for (std::size_t k = 0; k < raw.size(); ++k) {
    if ((prep.fault_mask[k] & 0x3Fu) != 0) continue;
    const ImuSample& s = prep.samples[k];
    // Slow rotation and near-1 g magnitude: little linear acceleration to bias the fit.
    if (s.gyro_rad_s.norm() > 0.5 || std::abs(s.accel_g.norm() - 1.0) > 0.15) continue;
    const auto q = interpolateRotation(set.vicon, raw.t[k] + lag, kMaxViconGapS);
    if (!q) continue;
    rows.push_back({accelCounts(raw.counts[k]), q->conjugate() * Vec3::UnitZ()});
  }
  return rows;
}

/// Huber IRLS fit of up_body = A counts + c, each output row independently.
void fitAccel(const std::vector<AccelRow>& rows, Mat3& A, Vec3& c, double* residual_rms) {
  UKFPANO_ENSURE(rows.size() >= 12);
  using Vec4 = Eigen::Vector4d;
  using Mat4 = Eigen::Matrix4d;
  double total_ss = 0;
  for (int axis = 0; axis < 3; ++axis) {
    Vec4 p = Vec4::Zero();
    double scale = 1.0;  // robust residual scale, g
    std::vector<double> w(rows.size(), 1.0);
    for (int it = 0; it < 6; ++it) {
      Mat4 H = Mat4::Zero();
      Vec4 g = Vec4::Zero();
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const Vec4 x(rows[i].counts.x(), rows[i].counts.y(), rows[i].counts.z(), 1.0);
        H += w[i] * x * x.transpose();
        g += w[i] * x * rows[i].up_body[axis];
      }
      p = H.ldlt().solve(g);
      std::vector<double> abs_res(rows.size());
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const Vec4 x(rows[i].counts.x(), rows[i].counts.y(), rows[i].counts.z(), 1.0);
        abs_res[i] = std::abs(x.dot(p) - rows[i].up_body[axis]);
      }
      std::vector<double> sorted = abs_res;
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      scale = std::max(1.4826 * sorted[sorted.size() / 2], 1e-6);  // MAD -> sigma
      const double k = 1.345 * scale;                              // Huber's 95% efficiency
      for (std::size_t i = 0; i < rows.size(); ++i) w[i] = abs_res[i] <= k ? 1.0 : k / abs_res[i];
    }
    A.row(axis) = p.head<3>().transpose();
    c[axis] = p[3];
    for (const AccelRow& r : rows) {
      const double e = A.row(axis).dot(r.counts) + c[axis] - r.up_body[axis];
      total_ss += e * e;
    }
  }
  if (residual_rms) *residual_rms = std::sqrt(total_ss / (3.0 * static_cast<double>(rows.size())));
}

}  // namespace

Calibration Calibration::datasheet() {
  Calibration c;
  const double accel_g_per_count = kVrefMv / kFullScale / kAccelMvPerG;
  const double gyro_rad_per_count =
      kVrefMv / kFullScale / kGyroMvPerDegS * std::numbers::pi / 180.0;
  const double zero = kFullScale / 2.0;
  c.accel_matrix = Vec3(-accel_g_per_count, -accel_g_per_count, accel_g_per_count).asDiagonal();
  c.accel_offset_g = -(c.accel_matrix * Vec3::Constant(zero));
  c.gyro_matrix = Mat3::Identity() * gyro_rad_per_count;
  c.gyro_bias_counts = Vec3::Constant(zero);
  c.method = "datasheet";
  return c;
}

Calibration Calibration::shipped() {
  namespace file = detail::shipped_calibration;
  Calibration c;
  c.accel_matrix =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(file::accel_matrix);
  c.accel_offset_g = Eigen::Map<const Vec3>(file::accel_offset_g);
  c.gyro_matrix = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(file::gyro_matrix);
  c.gyro_bias_counts = Eigen::Map<const Vec3>(file::gyro_bias_counts);
  c.vicon_lag_s = file::vicon_lag_s;
  c.method = file::method;
  return c;
}

ImuSample calibrateSample(double t, const Vec6& counts, const Calibration& cal,
                          const Vec3& gyro_bias_counts) {
  return {t, cal.gyro_matrix * (gyroCounts(counts) - gyro_bias_counts),
          cal.accel_matrix * accelCounts(counts) + cal.accel_offset_g};
}

PreparedImu prepareImu(const RawImuLog& raw, const Calibration& calibration) {
  PreparedImu p;
  p.static_interval = detectInitialStatic(raw);
  Vec6 rest;
  if (p.static_interval) {
    rest = p.static_interval->mean_counts;
    p.gyro_bias_counts = gyroCounts(rest);
  } else {
    // No static start: fall back to the learned bias and the accel reading at rest level.
    p.gyro_bias_counts = calibration.gyro_bias_counts;
    rest << calibration.accel_matrix.inverse() * (Vec3::UnitZ() - calibration.accel_offset_g),
        calibration.gyro_bias_counts;
  }
  // Counts: one step each; a count of channel c is worth |column c| of the calibration in g
  // or rad/s (whatever axis it maps to), for the rules stated in physical units.
  p.scale = {.step = Vec6::Ones(), .rest = rest, .rest_measured = p.static_interval.has_value()};
  p.scale.physical_per_unit << calibration.accel_matrix.colwise().norm().transpose(),
      calibration.gyro_matrix.colwise().norm().transpose();
  p.faults = detectImuFlatLines(raw, p.scale, p.fault_mask);
  p.samples.reserve(raw.size());
  for (std::size_t k = 0; k < raw.size(); ++k)
    p.samples.push_back(calibrateSample(raw.t[k], raw.counts[k], calibration, p.gyro_bias_counts));
  return p;
}

double estimateViconLag(const ImuLog& imu, const RotationLog& vicon, double max_lag_s,
                        double* correlation) {
  std::vector<double> grid_t, gyro_speed;
  grid_t.reserve(imu.size());
  for (const ImuSample& s : imu) {
    grid_t.push_back(s.t);
    gyro_speed.push_back(s.gyro_rad_s.norm());
  }
  const std::vector<double> vicon_speed = viconAngularSpeed(vicon);
  double best_lag = 0.0;
  double best = -2.0;
  for (double lag = -max_lag_s; lag <= max_lag_s + 1e-9; lag += 0.01) {
    const double r = correlationAt(grid_t, gyro_speed, vicon.t, vicon_speed, lag);
    if (r > best) {
      best = r;
      best_lag = lag;
    }
  }
  const double centre = best_lag;
  for (double lag = centre - 0.01; lag <= centre + 0.01 + 1e-9; lag += 0.0005) {
    const double r = correlationAt(grid_t, gyro_speed, vicon.t, vicon_speed, lag);
    if (r > best) {
      best = r;
      best_lag = lag;
    }
  }
  if (correlation) *correlation = best;
  return best_lag;
}

Calibration learnCalibration(std::span<const TrainingSet> sets, CalibrationReport* report) {
  UKFPANO_ENSURE(!sets.empty());
  Calibration cal = Calibration::datasheet();
  CalibrationReport rep;
  for (int round = 0; round < 2; ++round) {
    rep = {};
    std::vector<GyroRow> gyro;
    std::vector<AccelRow> accel;
    std::vector<double> lags;
    Vec3 bias_sum = Vec3::Zero();
    for (const TrainingSet& set : sets) {
      const PreparedImu prep = prepareImu(set.imu, cal);
      CalibrationReport::PerSet per{set.name, 0, 0, 0, 0};
      per.lag_s = estimateViconLag(prep.samples, set.vicon, 1.0, &per.lag_correlation);
      const auto g = gyroRows(set, prep, per.lag_s);
      const auto a = accelRows(set, prep, per.lag_s);
      per.gyro_windows = g.size();
      per.accel_samples = a.size();
      gyro.insert(gyro.end(), g.begin(), g.end());
      accel.insert(accel.end(), a.begin(), a.end());
      lags.push_back(per.lag_s);
      bias_sum += prep.gyro_bias_counts;
      rep.sets.push_back(per);
    }
    cal.gyro_matrix = fitGyroMatrix(gyro, &rep.gyro_residual_rms_rad);
    fitAccel(accel, cal.accel_matrix, cal.accel_offset_g, &rep.accel_residual_rms_g);
    cal.gyro_bias_counts = bias_sum / static_cast<double>(sets.size());
    std::nth_element(lags.begin(), lags.begin() + lags.size() / 2, lags.end());
    cal.vicon_lag_s = lags[lags.size() / 2];
  }
  cal.method =
      "learned from " + std::to_string(sets.size()) +
      " Vicon sets: gyro LS on 80 ms rotation increments, accel Huber-IRLS against gravity";
  if (report) *report = rep;
  return cal;
}

}  // namespace ukfpano
