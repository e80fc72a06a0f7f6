#pragma once
/// What the forward (filtering) pass keeps for the unscented RTS smoother (smoother.hpp), one
/// record per sample, written by OrientationFilter when a recorder is attached.
#include <Eigen/Core>
#include <vector>

#include "ukfpano/filter/models.hpp"

namespace ukfpano::detail {

template <int N>
struct ForwardStep {
  using Cov = Eigen::Matrix<double, N, N>;
  /// The prediction from the previous record to this one (Saerkkae 2008, eqs. 9-13): its mean,
  /// covariance and the cross-covariance C = cov(x_prev, x_pred), tangent at the previous
  /// filtered mean (rows) and at x_predicted (columns). `linked` false: no prediction joins
  /// this record to the previous one (the first sample, a numerical reset, predict-only
  /// mode), so the backward pass restarts here.
  AttitudeState x_predicted;
  Cov P_predicted = Cov::Zero();
  Cov cross = Cov::Zero();
  /// The filtered belief after this sample's correction (or the prediction where there was
  /// none).
  AttitudeState x_filtered;
  Cov P_filtered = Cov::Zero();
  bool linked = false;
};

/// The records of one run: steps3 for the 3-D state, steps6 for the 6-D (gyro bias) state;
/// only one of them is used.
struct ForwardPass {
  std::vector<ForwardStep<3>> steps3;
  std::vector<ForwardStep<6>> steps6;
};

}  // namespace ukfpano::detail
