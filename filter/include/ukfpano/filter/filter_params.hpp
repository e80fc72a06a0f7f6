#pragma once
/// The filter's noise and fault-handling parameters. Their values live in one place,
/// data/filter_params.json (tuned on ESE650 sets 1-9 by `ukfpano tune`), compiled in as the
/// defaults of every member: FilterParams{} is the shipped, tuned filter. Their names live in
/// one place too, kFilterParamFields, which the JSON reader and writer and the tuner walk.
#include <array>

#include "ukfpano/filter/detail/shipped_filter_params.hpp"

namespace ukfpano {

/// Densities are per sqrt(s), so that Q and R do not depend on the sample rate.
struct FilterParams {
  /// 6-D error state with gyro bias, else 3-D.
  bool bias_state = detail::shipped_filter_params::bias_state;
  /// rad/s/sqrt(Hz): Q_rot = gyro_noise^2 dt.
  double gyro_noise = detail::shipped_filter_params::gyro_noise;
  /// rad/s^2/sqrt(Hz): Q_bias = bias_walk^2 dt.
  double bias_walk = detail::shipped_filter_params::bias_walk;
  /// g, 1 sigma per axis of the unit gravity direction.
  double accel_noise = detail::shipped_filter_params::accel_noise;
  /// Adaptive R, "confidence factor" 1/alpha (docs/filter.md):
  ///   alpha = 1 + ((| |a| - 1 g |) / magnitude_tolerance)^2, then, if the innovation's
  ///   normalised squared norm d2 = nu^T (Pzz + alpha R)^-1 nu exceeds nis_gate,
  ///   alpha *= d2 / nis_gate, so an improbable measurement pulls the state by at most what a
  ///   gate-level innovation would.
  double magnitude_tolerance = detail::shipped_filter_params::magnitude_tolerance;  ///< g
  double nis_gate = detail::shipped_filter_params::nis_gate;
  /// Below this specific force (free fall) no update at all, g.
  double min_accel_g = detail::shipped_filter_params::min_accel_g;
  /// Process noise (rad/s/sqrt(Hz)) replacing the gyro on a stuck gyro channel: the axis is
  /// propagated with zero rate and this much uncertainty instead of a bogus rate.
  double fault_rate_noise = detail::shipped_filter_params::fault_rate_noise;
  double initial_attitude_sigma = detail::shipped_filter_params::initial_attitude_sigma;  ///< rad
  double initial_bias_sigma = detail::shipped_filter_params::initial_bias_sigma;          ///< rad/s
};

/// One parameter: its JSON key and member, the values it may take, and whether `ukfpano
/// tune` searches it.
struct FilterParamField {
  enum class Range { kFlag, kPositive, kNonNegative };
  const char* key;
  double FilterParams::*number;  ///< nullptr for the flag
  bool FilterParams::*flag;      ///< nullptr for numbers
  Range range;
  bool tuned;
};

/// Every parameter once. The tuner searches the `tuned` ones in this order (coordinate
/// descent: the order is part of its result). min_accel_g may be 0 (never skip an update).
inline constexpr std::array<FilterParamField, 10> kFilterParamFields = {{
    {"bias_state", nullptr, &FilterParams::bias_state, FilterParamField::Range::kFlag, false},
    {"gyro_noise", &FilterParams::gyro_noise, nullptr, FilterParamField::Range::kPositive, true},
    {"bias_walk", &FilterParams::bias_walk, nullptr, FilterParamField::Range::kPositive, true},
    {"accel_noise", &FilterParams::accel_noise, nullptr, FilterParamField::Range::kPositive, true},
    {"magnitude_tolerance", &FilterParams::magnitude_tolerance, nullptr,
     FilterParamField::Range::kPositive, true},
    {"nis_gate", &FilterParams::nis_gate, nullptr, FilterParamField::Range::kPositive, true},
    {"min_accel_g", &FilterParams::min_accel_g, nullptr, FilterParamField::Range::kNonNegative,
     false},
    {"fault_rate_noise", &FilterParams::fault_rate_noise, nullptr,
     FilterParamField::Range::kPositive, false},
    {"initial_attitude_sigma", &FilterParams::initial_attitude_sigma, nullptr,
     FilterParamField::Range::kPositive, false},
    {"initial_bias_sigma", &FilterParams::initial_bias_sigma, nullptr,
     FilterParamField::Range::kPositive, false},
}};

}  // namespace ukfpano
