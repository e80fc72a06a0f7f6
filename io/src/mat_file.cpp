#include "mat_file.hpp"

#include <cmath>
#include <cstdint>
#include <fstream>

#include "ukfpano/io/errors.hpp"

namespace ukfpano::io {
namespace {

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

}  // namespace

MatFile openMat(const std::filesystem::path& path) {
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
  for (int i = 0; i < v->rank; ++i) {
    if (i > 0) s += 'x';
    s += std::to_string(v->dims[i]);
  }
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

}  // namespace ukfpano::io
