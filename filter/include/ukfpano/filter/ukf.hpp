#pragma once
/// Quaternion Unscented Kalman Filter after Kraft 2003 ("A Quaternion-based Unscented Kalman
/// Filter for Orientation Tracking"), error state in the tangent space:
///   N = 3: rotation vector only;   N = 6: rotation vector + gyro bias (rad/s).
/// Sigma points are 2N columns of +-sqrt(N (P + Q)) mapped onto the state with boxplus
/// (Kraft eq. 34-36; sqrt(N) rather than the paper's sqrt(2N), so that the 2N equally
/// weighted points reproduce P + Q exactly). The UKF knows nothing of the models: callers pass
/// the process f(x) and measurement h(x) functions.
#include <Eigen/Cholesky>
#include <array>
#include <optional>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/result.hpp"
#include "ukfpano/filter/detail/column_solve.hpp"
#include "ukfpano/filter/models.hpp"

namespace ukfpano {

template <int N>
class QuaternionUkf {
  static_assert(N == 3 || N == 6, "error state is rotation (3) or rotation + gyro bias (6)");

 public:
  using Cov = Eigen::Matrix<double, N, N>;
  using Tangent = Eigen::Matrix<double, N, 1>;
  static constexpr int kSigmaCount = 2 * N;

  /// Predicted measurement statistics of the last propagated sigma set (Kraft eq. 37-41).
  struct MeasurementPrediction {
    Vec3 z_mean = Vec3::Zero();
    Mat3 Pzz = Mat3::Zero();  ///< without measurement noise
    Eigen::Matrix<double, N, 3> Pxz = Eigen::Matrix<double, N, 3>::Zero();
  };

  QuaternionUkf(const AttitudeState& x0, const Cov& P0) : x_(x0), P_(P0) {}

  const AttitudeState& state() const { return x_; }
  const Cov& covariance() const { return P_; }

  /// Replaces the belief (used after a numerical failure).
  void reset(const AttitudeState& x, const Cov& P) {
    x_ = x;
    P_ = P;
    propagated_ = false;
  }

  /// Time update with process noise Q (already scaled by dt). Fails, leaving the belief
  /// untouched, when P + Q is not positive definite or the sigma mean does not converge.
  template <class Process>
  Status predict(const Cov& Q, Process&& f) {
    const Eigen::LLT<Cov> llt(static_cast<double>(N) * (P_ + Q));
    if (llt.info() != Eigen::Success) return Failure{"P + Q is not positive definite"};
    const Cov S = llt.matrixL();
    for (int j = 0; j < N; ++j) {
      sigma_[j] = f(boxplusState(x_, S.col(j)));
      sigma_[j + N] = f(boxplusState(x_, -S.col(j)));
    }
    const AttitudeState guess = f(x_);
    const std::optional<AttitudeState> mean = sigmaMean(guess);  // fills deviation_
    if (!mean) return Failure{"the sigma-point mean did not converge"};
    Cov P = Cov::Zero();
    for (int i = 0; i < kSigmaCount; ++i) P.noalias() += deviation_[i] * deviation_[i].transpose();
    P_prior_ = P_;
    S_ = S;
    x_ = *mean;
    P_ = symmetric(P / kSigmaCount);
    propagated_ = true;
    return {};
  }

  /// Cross-covariance C = E[(x_k - m_k)(x_k+1 - m_k+1|k)^T] between the belief before the last
  /// successful predict() (tangent at its mean) and the predicted state (tangent at the
  /// predicted mean): what the unscented RTS smoother needs (Saerkkae 2008, eq. 13, D_k+1).
  /// The sigma points carry x_k and the process noise together (columns of S = sqrt(N (P +
  /// Q))), so their raw cross-covariance Chat = S D^T / (2N), with D_j = y_j - y_j+N, is that
  /// of x_k + w; the statistical linearisation A = Chat^T (P + Q)^-1 of the process gives the
  /// part of x_k alone, C = P A^T = P S^-T D^T / 2 (exact for a linear process). Requires a
  /// successful predict() since the last reset().
  Cov predictionCrossCovariance() const {
    UKFPANO_ENSURE(propagated_);
    Cov D;
    for (int j = 0; j < N; ++j) D.col(j) = deviation_[j] - deviation_[j + N];
    // S^-T D^T = (D S^-1)^T: one triangular solve.
    const Cov SinvT_DT = detail::solveByColumns(
        S_.template triangularView<Eigen::Lower>().transpose(), Cov(D.transpose()));
    return 0.5 * P_prior_ * SinvT_DT;
  }

  /// Pushes the propagated sigma points through h. Requires a successful predict() since the
  /// last update, as in Kraft's filter, which reuses the transformed set Y_i.
  template <class Measurement>
  MeasurementPrediction predictMeasurement(Measurement&& h) {
    UKFPANO_ENSURE(propagated_);
    std::array<Vec3, kSigmaCount> Z;
    MeasurementPrediction m;
    for (int i = 0; i < kSigmaCount; ++i) {
      Z[i] = h(sigma_[i]);
      m.z_mean += Z[i];
    }
    m.z_mean /= kSigmaCount;
    for (int i = 0; i < kSigmaCount; ++i) {
      const Vec3 dz = Z[i] - m.z_mean;
      m.Pzz.noalias() += dz * dz.transpose();
      m.Pxz.noalias() += deviation_[i] * dz.transpose();
    }
    m.Pzz /= kSigmaCount;
    m.Pxz /= kSigmaCount;
    return m;
  }

  /// Kalman update with measurement z and noise R (Kraft eq. 42-46): the correction K nu is
  /// applied by quaternion multiplication (boxplus), never by adding quaternions.
  ///
  /// Heading is unobservable from gravity, yet the tilt corrections of earlier updates leave a
  /// genuine yaw-tilt correlation in P (the tangent frame moves with each correction), through
  /// which an optimal gain would feed accelerometer noise and linear acceleration into yaw.
  /// With `unobservable_axis` (the body-frame direction of world up) the rotation rows of the
  /// gain are projected onto the plane normal to it, and P is updated with the general
  /// (Joseph-equivalent) formula P - K Pxz^T - Pxz K^T + K Pvv K^T valid for any gain, so it
  /// stays consistent. Fails, leaving the belief untouched, if Pvv is not positive definite.
  Status update(const MeasurementPrediction& m, const Vec3& z, const Mat3& R,
                const std::optional<Vec3>& unobservable_axis = std::nullopt) {
    const Mat3 Pvv = m.Pzz + R;
    const Eigen::LLT<Mat3> llt(Pvv);
    if (llt.info() != Eigen::Success)
      return Failure{"the innovation covariance is not positive definite"};
    Eigen::Matrix<double, N, 3> K =
        detail::solveByColumns(llt, Eigen::Matrix<double, 3, N>(m.Pxz.transpose())).transpose();
    if (unobservable_axis) {
      const Vec3 u = unobservable_axis->normalized();
      K.template topRows<3>() -= u * (u.transpose() * K.template topRows<3>());
    }
    const Tangent correction = K * (z - m.z_mean);
    x_ = boxplusState(x_, correction);
    const Cov KPxzT = K * m.Pxz.transpose();
    P_ = symmetric(P_ - KPxzT - KPxzT.transpose() + K * Pvv * K.transpose());
    propagated_ = false;
    return {};
  }

  /// A step with no rotation part keeps the quaternion as it is: the bias-only sigma points of
  /// the 6-D state (columns 3-5 of the lower-triangular S) skip an exponential.
  static AttitudeState boxplusState(const AttitudeState& x, const Tangent& d) {
    AttitudeState out{d.template head<3>().isZero(0.0)
                          ? x.q_world_body
                          : boxplus(x.q_world_body, d.template head<3>()).normalized(),
                      x.gyro_bias_rad_s};
    if constexpr (N == 6) out.gyro_bias_rad_s += d.template tail<3>();
    return out;
  }

  static Tangent boxminusState(const AttitudeState& a, const AttitudeState& b) {
    Tangent d;
    d.template head<3>() = boxminus(a.q_world_body, b.q_world_body);
    if constexpr (N == 6) d.template tail<3>() = a.gyro_bias_rad_s - b.gyro_bias_rad_s;
    return d;
  }

 private:
  static Cov symmetric(const Cov& P) { return 0.5 * (P + P.transpose()); }

  /// Iterative mean of the sigma set (Kraft sec. 3.4): the gradient-descent quaternion mean,
  /// started at f(x), which is the exact mean for the 3-D state (the pairs +-s_j turned by the
  /// same increment stay symmetric) and within about a microradian of it for the 6-D one (the
  /// bias parts of the attitude points turn the pairs by different increments); biases average
  /// linearly. Stops once a step is below kTolerance: the error left after a step s is of
  /// order |s| |e|^2 (e the spread, < 0.3 rad), under 1e-7 rad.
  /// Also leaves each point's deviation from the mean in deviation_ (Kraft's W'_i): the last
  /// iteration's e_i = Log(mean_old^-1 q_i) less its step s, which is Log(mean^-1 q_i) to
  /// |e_i x s| / 2 < 2e-7 rad (the first-order BCH term, which averages to zero over the set),
  /// so no further pass of logarithms is needed.
  std::optional<AttitudeState> sigmaMean(const AttitudeState& guess) {
    AttitudeState mean = guess;
    constexpr int kMaxIterations = 20;
    constexpr double kTolerance = 1e-6;  // rad, a thousandth of the attitude noise
    for (int it = 0; it < kMaxIterations; ++it) {
      Vec3 step = Vec3::Zero();
      for (int i = 0; i < kSigmaCount; ++i) {
        deviation_[i].template head<3>() = boxminus(sigma_[i].q_world_body, mean.q_world_body);
        step += deviation_[i].template head<3>();
      }
      step /= kSigmaCount;
      mean.q_world_body = boxplus(mean.q_world_body, step).normalized();
      if (step.squaredNorm() < kTolerance * kTolerance) {
        for (Tangent& d : deviation_) d.template head<3>() -= step;
        if constexpr (N == 6) {
          mean.gyro_bias_rad_s.setZero();
          for (const AttitudeState& s : sigma_) mean.gyro_bias_rad_s += s.gyro_bias_rad_s;
          mean.gyro_bias_rad_s /= kSigmaCount;
          for (int i = 0; i < kSigmaCount; ++i)
            deviation_[i].template tail<3>() = sigma_[i].gyro_bias_rad_s - mean.gyro_bias_rad_s;
        }
        return mean;
      }
    }
    return std::nullopt;
  }

  AttitudeState x_;
  Cov P_;
  Cov P_prior_ = Cov::Zero();  ///< P before the last predict()
  Cov S_ = Cov::Zero();        ///< its sigma-point square root sqrt(N (P + Q))
  std::array<AttitudeState, kSigmaCount> sigma_{};
  std::array<Tangent, kSigmaCount> deviation_{};
  bool propagated_ = false;
};

}  // namespace ukfpano
