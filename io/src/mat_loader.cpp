#include "ukfpano/io/mat_loader.hpp"

#include <cstdint>
#include <string>

#include "mat_file.hpp"
#include "ukfpano/filter/faults.hpp"
#include "ukfpano/io/errors.hpp"

namespace ukfpano::io {

RawImuLog loadEse650Imu(const std::filesystem::path& path) {
  MatFile file = openMat(path);
  MatVar vals = readVariable(file.get(), path, "vals");
  const std::vector<double> t = readTimestamps(file.get(), path);
  if (vals->rank != 2 || vals->dims[0] != 6)
    throw InputError(path.string(), "'vals' must be 6 x N, found " + shapeOf(vals.get()));
  const std::size_t n = vals->dims[1];
  if (n != t.size())
    throw InputError(path.string(), "'vals' has " + std::to_string(n) + " samples but 'ts' has " +
                                        std::to_string(t.size()));
  RawImuLog log;
  log.t = t;
  log.counts.resize(n);
  // File rows: Ax Ay Az Wz Wx Wy -> channels Ax Ay Az Wx Wy Wz.
  constexpr int kFileRowOf[kChannelCount] = {0, 1, 2, 4, 5, 3};
  auto fill = [&](auto const* data) {
    for (std::size_t k = 0; k < n; ++k)
      for (int c = 0; c < kChannelCount; ++c)
        log.counts[k][c] = static_cast<double>(data[k * 6 + kFileRowOf[c]]);
  };
  switch (vals->class_type) {
    case MAT_C_UINT16:
      fill(static_cast<const std::uint16_t*>(vals->data));
      break;
    case MAT_C_DOUBLE:
      fill(static_cast<const double*>(vals->data));
      break;
    default:
      throw InputError(path.string(), "'vals' must be uint16 A/D counts (or double), found class " +
                                          std::to_string(vals->class_type));
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!log.counts[k].allFinite() || (log.counts[k].array() < 0).any() ||
        (log.counts[k].array() > 1023).any())
      throw InputError(path.string(), "'vals' sample " + std::to_string(k) +
                                          " is not a 10-bit count (0..1023, finite)");
  }
  return log;
}

ViconLog loadVicon(const std::filesystem::path& path) {
  MatFile file = openMat(path);
  MatVar rots = readVariable(file.get(), path, "rots");
  const std::vector<double> t = readTimestamps(file.get(), path);
  if (rots->class_type != MAT_C_DOUBLE) throw InputError(path.string(), "'rots' must be double");
  if (rots->rank != 3 || rots->dims[0] != 3 || rots->dims[1] != 3)
    throw InputError(path.string(), "'rots' must be 3 x 3 x N, found " + shapeOf(rots.get()));
  const std::size_t n = rots->dims[2];
  if (n != t.size())
    throw InputError(path.string(), "'rots' has " + std::to_string(n) + " frames but 'ts' has " +
                                        std::to_string(t.size()));
  const double* d = static_cast<const double*>(rots->data);
  ViconLog v;
  v.rotations.t = t;
  v.rotations.q_world_body.resize(n, Quat::Identity());
  v.rotations.valid.resize(n, false);
  v.matrices.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    Mat3 R;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) R(r, c) = d[k * 9 + c * 3 + r];  // column-major
    v.matrices[k] = R;
    if (!R.allFinite()) continue;
    v.rotations.q_world_body[k] = Quat(R).normalized();
    v.rotations.valid[k] = true;
  }
  return v;
}

RotationLog loadViconChecked(const std::filesystem::path& path,
                             std::vector<FaultInterval>& faults) {
  ViconLog v = loadVicon(path);
  const auto found = detectViconFaults(v.rotations, v.matrices);
  faults.insert(faults.end(), found.begin(), found.end());
  return std::move(v.rotations);
}

}  // namespace ukfpano::io
