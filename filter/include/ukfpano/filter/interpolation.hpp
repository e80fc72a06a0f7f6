#pragma once
#include <optional>

#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano {

/// Orientation at time t by slerp between the two valid frames around t. nullopt outside the
/// log, or when the bracketing valid frames are more than max_gap_s apart (a tracking gap
/// is not bridged).
std::optional<Quat> interpolateRotation(const RotationLog& log, double t, double max_gap_s);

}  // namespace ukfpano
