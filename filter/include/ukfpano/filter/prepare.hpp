#pragma once
#include "ukfpano/filter/calibration.hpp"

namespace ukfpano {

/// Static detection, gyro-bias removal and stuck-channel detection for a log that is already
/// in physical units (CSV from another device), with the same rules as prepareImu() and
/// tolerances in rad/s and g instead of counts.
PreparedImu prepareCalibratedImu(const ImuLog& log);

}  // namespace ukfpano
