#pragma once
/// Process and measurement models, kept apart from the UKF that moves sigma points through
/// them.
#include "ukfpano/filter/quaternion.hpp"

namespace ukfpano {

/// Filter state: orientation plus (optionally estimated) gyro bias.
struct AttitudeState {
  Quat q_world_body = Quat::Identity();
  Vec3 gyro_bias_rad_s = Vec3::Zero();
};

/// Process model with the gyro as control input (Kraft 2003, eq. 9-10 with omega taken from
/// the measurement instead of the state): q' = q * Exp((omega - b) dt), b' = b.
inline AttitudeState processModel(const AttitudeState& x, const Vec3& gyro_rad_s, double dt) {
  return {boxplus(x.q_world_body, (gyro_rad_s - x.gyro_bias_rad_s) * dt), x.gyro_bias_rad_s};
}

/// Measurement model: the unit "up" direction expressed in the body frame, which a static
/// accelerometer measures (Kraft 2003, eq. 20 with g normalised): h(x) = R_world_body^T e_z.
inline Vec3 gravityModel(const AttitudeState& x) {
  return x.q_world_body.conjugate() * Vec3::UnitZ();
}

}  // namespace ukfpano
