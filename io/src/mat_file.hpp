#pragma once
/// matio helpers shared by the .mat loaders: every failure throws InputError naming the file.
#include <matio.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace ukfpano::io {

namespace mat5 {
/// MAT 5 element types (MATLAB "MAT-File Format", table 1-1) that the readers look at.
enum : std::uint32_t {
  kMiInt8 = 1,
  kMiUint8 = 2,
  kMiInt32 = 5,
  kMiUint32 = 6,
  kMiMatrix = 14,
  kMiCompressed = 15
};

/// The little-endian 32-bit word at p (MAT 5 files written on little-endian machines; the
/// readers refuse the other byte order).
inline std::uint32_t le32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}
}  // namespace mat5

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;
using MatVar = std::unique_ptr<matvar_t, VarFreer>;

/// Opens a MAT file for reading after checking it exists, is not empty and is not truncated.
MatFile openMat(const std::filesystem::path& path);

/// The variable's header (class, dimensions; no data), nullptr when it is missing; InputError
/// when it declares more elements than the file can hold.
MatVar readVariableInfo(mat_t* file, const std::filesystem::path& path, const char* name);

/// A real, non-empty variable, or InputError.
MatVar readVariable(mat_t* file, const std::filesystem::path& path, const char* name);

/// "3x3x100".
std::string shapeOf(const matvar_t* v);

/// `ts`: a finite, strictly increasing 1 x N double vector.
std::vector<double> readTimestamps(mat_t* file, const std::filesystem::path& path);

}  // namespace ukfpano::io
