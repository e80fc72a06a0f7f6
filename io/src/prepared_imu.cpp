#include "ukfpano/filter/prepare.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/imu_formats.hpp"
#include "ukfpano/io/mat_loader.hpp"

namespace ukfpano::io {

PreparedImu loadPreparedImu(const std::filesystem::path& path, const Calibration& calibration) {
  if (detectImuFormat(path) != ImuFileFormat::kEse650Mat) {
    const ImuLog log = loadImuAnyFormat(path);
    if (log.size() < 2) throw InputError(path.string(), "needs at least 2 samples");
    return prepareCalibratedImu(log);
  }
  const RawImuLog raw = loadEse650Imu(path);
  if (raw.size() < 2) throw InputError(path.string(), "needs at least 2 samples");
  return prepareImu(raw, calibration);
}

}  // namespace ukfpano::io
