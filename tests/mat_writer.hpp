#pragma once
/// Writes small MATLAB v5 files for loader tests (good and deliberately broken ones).
#include <matio.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace ukfpano::test {

struct MatVariable {
  std::string name;
  matio_classes class_type;
  matio_types data_type;
  std::vector<size_t> dims;
  const void* data;
};

inline void writeMat(const std::filesystem::path& path, const std::vector<MatVariable>& vars,
                     matio_compression compression = MAT_COMPRESSION_ZLIB) {
  mat_t* mat = Mat_CreateVer(path.string().c_str(), nullptr, MAT_FT_MAT5);
  if (!mat) throw std::runtime_error("cannot create " + path.string());
  for (const MatVariable& v : vars) {
    std::vector<size_t> dims = v.dims;
    matvar_t* var =
        Mat_VarCreate(v.name.c_str(), v.class_type, v.data_type, static_cast<int>(dims.size()),
                      dims.data(), const_cast<void*>(v.data), 0);
    Mat_VarWrite(mat, var, compression);
    Mat_VarFree(var);
  }
  Mat_Close(mat);
}

/// A valid imuRaw-style file with n samples at 100 Hz, all channels at `level` counts.
inline void writeImuMat(const std::filesystem::path& path, size_t n, std::vector<double> ts = {},
                        std::uint16_t level = 500) {
  std::vector<std::uint16_t> vals(6 * n, level);
  if (ts.empty())
    for (size_t i = 0; i < n; ++i) ts.push_back(1000.0 + 0.01 * static_cast<double>(i));
  writeMat(path, {{"vals", MAT_C_UINT16, MAT_T_UINT16, {6, n}, vals.data()},
                  {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, ts.size()}, ts.data()}});
}

}  // namespace ukfpano::test
