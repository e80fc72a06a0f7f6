#include "ukfpano/io/mat_loader.hpp"

#include <matio.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>

#include "ukfpano/io/errors.hpp"

namespace ukfpano::io {
namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;
using MatVar = std::unique_ptr<matvar_t, VarFreer>;

/// matio reads a cut-off compressed element as zeros without an error, so the top-level
/// element tags of a MAT 5 file (128-byte header, then 8-byte tags: type, byte count) are
/// walked first: each element must fit in the file.
void checkNotTruncated(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  char header[128];
  if (!in.read(header, sizeof header))
    throw InputError(path.string(), "truncated file (no MAT header)");
  if (header[126] != 'I' || header[127] != 'M') return;  // big-endian or v4: left to matio
  std::uintmax_t offset = 128;
  while (offset < size) {
    std::uint32_t tag[2];
    in.seekg(static_cast<std::streamoff>(offset));
    if (!in.read(reinterpret_cast<char*>(tag), sizeof tag) || offset + 8 + tag[1] > size)
      throw InputError(path.string(), "truncated file (element at byte " + std::to_string(offset) +
                                          " runs past the end)");
    offset += 8 + tag[1] + (tag[0] == 14 ? (8 - tag[1] % 8) % 8 : 0);  // matrices pad to 8
  }
}

MatFile open(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path.string(), "no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path.string(), "is a directory");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size == 0) throw InputError(path.string(), "empty file");
  checkNotTruncated(path, size);
  MatFile f(Mat_Open(path.string().c_str(), MAT_ACC_RDONLY));
  if (!f) throw InputError(path.string(), "not a readable MATLAB .mat file");
  return f;
}

MatVar readVariable(mat_t* file, const std::filesystem::path& path, const char* name) {
  MatVar v(Mat_VarRead(file, name));
  if (!v)
    throw InputError(path.string(),
                     std::string("missing variable '") + name + "' (or truncated file)");
  if (v->isComplex || v->data == nullptr)
    throw InputError(path.string(), std::string("variable '") + name + "' has no real data");
  return v;
}

std::string shapeOf(const matvar_t* v) {
  std::string s;
  for (int i = 0; i < v->rank; ++i) s += (i ? "x" : "") + std::to_string(v->dims[i]);
  return s;
}

std::vector<double> readTimestamps(mat_t* file, const std::filesystem::path& path) {
  MatVar ts = readVariable(file, path, "ts");
  if (ts->class_type != MAT_C_DOUBLE)
    throw InputError(path.string(),
                     "'ts' must be double, found class " + std::to_string(ts->class_type));
  if (ts->rank != 2 || (ts->dims[0] != 1 && ts->dims[1] != 1))
    throw InputError(path.string(), "'ts' must be a 1 x N vector, found " + shapeOf(ts.get()));
  const std::size_t n = ts->dims[0] * ts->dims[1];
  if (n == 0) throw InputError(path.string(), "'ts' is empty");
  const double* d = static_cast<const double*>(ts->data);
  std::vector<double> t(d, d + n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(t[i]))
      throw InputError(path.string(), "'ts' has a non-finite value at index " + std::to_string(i));
    if (i > 0 && t[i] <= t[i - 1])
      throw InputError(path.string(), std::string("'ts' is not strictly increasing at index ") +
                                          std::to_string(i) +
                                          (t[i] == t[i - 1] ? " (duplicate)" : ""));
  }
  return t;
}

}  // namespace

RawImuLog loadEse650Imu(const std::filesystem::path& path) {
  MatFile file = open(path);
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
  MatFile file = open(path);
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

}  // namespace ukfpano::io
