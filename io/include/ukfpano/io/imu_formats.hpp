#pragma once
/// The IMU logs in physical units that `--imu` reads besides the ESE650 .mat, and the one
/// entry point that picks the reader. Formats and axes: docs/conventions.md.
#include <filesystem>

#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano::io {

enum class ImuFileFormat {
  kEse650Mat,     ///< MATLAB v5 raw counts (io::loadEse650Imu; needs a calibration)
  kImuCsv,        ///< `t,gx,gy,gz,ax,ay,az` (io::loadImuCsv)
  kGyroflowGcsv,  ///< Gyroflow .gcsv (loadGyroflowGcsv)
  kEurocCsv,      ///< EuRoC/ASL imu0/data.csv (loadEurocImuCsv)
  kGoproMp4,      ///< MP4/MOV with a GPMF track (loadGoproImu)
};
const char* imuFileFormatName(ImuFileFormat format);

/// The format of `path` from its first bytes (MATLAB header, ISO BMFF box type, the text
/// headers), else from its extension (.mat, .mp4/.mov, .gcsv, .csv). Throws InputError for a
/// missing file, a directory, or content and extension that name no format.
ImuFileFormat detectImuFormat(const std::filesystem::path& path);

/// Gyroflow .gcsv (docs.gyroflow.xyz, "GCSV Format"): first line `GYROFLOW IMU LOG` or
/// `CAMERA IMU LOG`, then `key,value` lines (`orientation`, `tscale`, `gscale`, `ascale`
/// required), then the header `t,gx,gy,gz,ax,ay,az` (optionally `,mx,my,mz`, ignored) and raw
/// rows. t * tscale is seconds, gyro * gscale rad/s, accel * ascale g; `orientation` names the
/// camera axis of each logged axis (bodyFromAxisLetters) and is applied to both.
ImuLog loadGyroflowGcsv(const std::filesystem::path& path);

/// EuRoC/ASL `imu0/data.csv`: header `#timestamp [ns],w_RS_S_x [rad s^-1],...,a_RS_S_z
/// [m s^-2]`, rows of integer nanoseconds, gyro rad/s, accel m/s^2 (to g with 9.80665), in the
/// sensor frame S, taken as the body frame as it is (t = ns * 1e-9 s, about 0.3 us rounding).
ImuLog loadEurocImuCsv(const std::filesystem::path& path);

/// A log in physical units of any format above but the .mat (which holds raw counts and
/// throws InputError here: it needs a calibration, loadPreparedImu).
ImuLog loadImuAnyFormat(const std::filesystem::path& path);

/// What `--imu` reads, ready for the filter: an ESE650 .mat calibrated with `calibration`
/// (prepareImu), any other format through prepareCalibratedImu. InputError for a recording of
/// fewer than 2 samples. The one path of the commands, `bench estimate --imu` and the Python
/// module's estimate.
PreparedImu loadPreparedImu(const std::filesystem::path& path, const Calibration& calibration);

}  // namespace ukfpano::io
