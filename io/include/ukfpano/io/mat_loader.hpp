#pragma once
/// Loaders for the ESE650 MATLAB files (matio). Every problem throws InputError naming the
/// file: missing file or variable, wrong class or shape, NaN/Inf where not allowed, timestamps
/// that do not strictly increase, empty or truncated files.
#include <filesystem>
#include <vector>

#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano::io {

/// `imuRawN.mat`: `vals` 6 x N uint16 (rows Ax Ay Az Wz Wx Wy), `ts` 1 x N double.
/// Returns counts reordered to Ax Ay Az Wx Wy Wz.
RawImuLog loadEse650Imu(const std::filesystem::path& path);

struct ViconLog {
  RotationLog rotations;       ///< NaN frames have valid = false
  std::vector<Mat3> matrices;  ///< as stored, R_world_body, NaN kept
};

/// `viconRotN.mat`: `rots` 3 x 3 x N double (body -> world), `ts` 1 x N double. NaN frames
/// are allowed (tracking lost) and returned invalid; fault detection marks the rest.
ViconLog loadVicon(const std::filesystem::path& path);

/// loadVicon, then detectViconFaults: NaN frames, non-rotations and marker swaps marked
/// invalid, their intervals appended to `faults`. What the commands and the Python module read.
RotationLog loadViconChecked(const std::filesystem::path& path, std::vector<FaultInterval>& faults);

}  // namespace ukfpano::io
