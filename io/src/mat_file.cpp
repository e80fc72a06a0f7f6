#include "mat_file.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ukfpano/io/errors.hpp"

namespace ukfpano::io {
namespace {

/// zlib cannot inflate more than about 1032:1, so a variable whose declared size exceeds
/// this many times the file cannot be in it (and would make matio allocate it first).
constexpr std::uintmax_t kMaxInflation = 1100;

/// How much of an uncompressed variable the structure walk reads: all of it in any file of
/// the ESE650 kind (their largest variable is a few MB), sub-element tags beyond it unchecked.
constexpr std::uint32_t kHeadWindow = 64u << 20;

/// How much of a compressed variable the walk reads and inflates: its header and, for all but
/// large variables, every sub-element tag.
constexpr std::uint32_t kInflateWindow = 64u << 10;

/// Array classes (the low byte of the first array-flags word) and the complex flag (its second
/// byte): 1 cell, 2 struct, 3 object, 4 char, 5 sparse, 6-15 numeric; above 15 matio cannot read.
enum : std::uint8_t { kMxChar = 4, kMxSparse = 5, kMxLastNumeric = 15, kComplexFlag = 0x08 };

using namespace mat5;

/// The header of a miMATRIX element's contents (array flags, dimensions, name), as far as
/// `head` holds it, checked against `element_bytes`, the contents' declared size: matio
/// allocates from these tags before it reads, so a corrupt tag would ask for gigabytes.
/// Returns a problem, or an empty string.
std::string checkMatrixHeader(const std::vector<std::uint8_t>& head, std::uint64_t element_bytes) {
  std::size_t at = 0;
  for (int k = 0; k < 3; ++k) {
    if (at + 8 > head.size()) {
      // Cut off by the window is fine; a whole element that ends here is not.
      if (k == 0 || head.size() >= element_bytes) return "incomplete matrix header";
      return "";
    }
    const std::uint32_t t0 = le32(&head[at]);
    const bool small = (t0 >> 16) != 0;  // small data element: type, byte count, 4 bytes in 8
    const std::uint32_t type = small ? t0 & 0xFFFF : t0;
    const std::uint32_t size = small ? t0 >> 16 : le32(&head[at + 4]);
    if (!small && at + 8 + std::uint64_t(size) > element_bytes)
      return "matrix sub-element of " + std::to_string(size) + " bytes in " +
             std::to_string(element_bytes);
    // matio reads the flags and the dimensions tag from fixed offsets, so anything but two
    // uint32 flags words followed by an int32 list of at least two dimensions misleads it.
    if (k == 0 && (small || type != kMiUint32 || size != 8)) return "malformed array flags";
    if (k == 0 && head.size() < 16) return "incomplete matrix header";
    if (k == 0 && (head[8] < 1 || head[8] > kMxLastNumeric))  // head[8]: the class byte
      return "unsupported array class " + std::to_string(head[8]);
    if (k == 1) {
      if (small || type != kMiInt32 || size % 4 != 0 || size < 8) return "malformed dimensions";
      // Each element of any array but a sparse one takes at least one stored byte (a struct's
      // or cell's elements are nested matrices); a sparse one stores each non-zero.
      const std::uint64_t limit = kMaxInflation * element_bytes + 4096;
      const bool sparse = head[8] == kMxSparse;
      if (sparse && le32(&head[12]) > limit)  // the second flags word: nzmax
        return "sparse array of " + std::to_string(le32(&head[12])) + " non-zeros in " +
               std::to_string(element_bytes) + " bytes";
      std::uint64_t count = 1;
      for (std::uint32_t i = 0; !sparse && i < size / 4 && at + 12 + 4 * i <= head.size(); ++i) {
        const std::uint64_t d = std::max<std::uint64_t>(1, le32(&head[at + 8 + 4 * i]));
        if (count > limit / d)  // tested before multiplying: no wrap-around
          return "dimensions of over " + std::to_string(limit) + " elements in " +
                 std::to_string(element_bytes) + " bytes";
        count *= d;
      }
    }
    if (k == 2 && type != kMiInt8) return "malformed variable name";
    at += small ? 8 : 8 + size + (8 - size % 8) % 8;
  }
  // The rest (real and imaginary data, field names, nested arrays): every sub-element as far as
  // `head` holds, since matio allocates each one's declared size before reading it.
  int found = 0;
  while (at + 8 <= head.size() && at < element_bytes) {
    ++found;
    const std::uint32_t t0 = le32(&head[at]);
    if (t0 >> 16) {
      at += 8;
      continue;
    }
    const std::uint64_t size = le32(&head[at + 4]);
    if (at + 8 + size > element_bytes)
      return "data sub-element of " + std::to_string(size) + " bytes in " +
             std::to_string(element_bytes);
    at += 8 + size + (8 - size % 8) % 8;
  }
  // A char, numeric or sparse array (row indices, column starts, values) whose data is not in
  // its element would have matio read the next tags past it, from the following variable or
  // beyond the file. Cells, structs and objects hold nested matrices instead.
  const std::uint8_t cls = head[8];
  const int required = (cls == kMxSparse ? 3 : 1) + ((head[9] & kComplexFlag) ? 1 : 0);
  if (cls >= kMxChar && head.size() >= element_bytes && found < required)
    return "data missing from the variable";
  return "";
}

/// The first bytes of a compressed element's inflated contents (at most `want`).
std::optional<std::vector<std::uint8_t>> inflatePrefix(const std::vector<std::uint8_t>& in,
                                                       std::size_t want) {
  std::vector<std::uint8_t> out(want);
  z_stream z{};
  if (inflateInit(&z) != Z_OK) return std::nullopt;
  z.next_in = const_cast<Bytef*>(in.data());
  z.avail_in = uInt(in.size());
  z.next_out = out.data();
  z.avail_out = uInt(out.size());
  const int r = inflate(&z, Z_SYNC_FLUSH);
  const std::size_t produced = out.size() - std::min<std::size_t>(z.avail_out, out.size());
  out.erase(out.begin() + std::ptrdiff_t(produced), out.end());  // shrinks only
  inflateEnd(&z);
  if (r != Z_OK && r != Z_STREAM_END && r != Z_BUF_ERROR) return std::nullopt;
  return out;
}

/// The structure of a MAT 5 file (128-byte header, then elements with 8-byte tags: type,
/// byte count) is walked before matio sees it: matio reads a cut-off compressed element as
/// zeros without an error, and allocates whatever a corrupt tag asks for. Every element must
/// fit in the file, and every variable's header must fit in its element.
void checkStructure(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::uint8_t header[128];
  if (!in.read(reinterpret_cast<char*>(header), sizeof header))
    throw InputError(path.string(), "truncated file (no MAT header)");
  if (header[126] == 'M' && header[127] == 'I')
    throw InputError(path.string(), "big-endian MAT files are not supported");
  if (header[126] != 'I' || header[127] != 'M')
    throw InputError(path.string(),
                     "not a readable MATLAB 5/7 .mat file (MATLAB v4 is not supported)");
  if (header[124] != 0x00 || header[125] != 0x01)
    throw InputError(path.string(), "MATLAB v7.3 (HDF5) files are not supported: save with -v7");
  std::uintmax_t offset = 128;
  while (offset < size) {
    std::uint8_t tag[8];
    in.seekg(static_cast<std::streamoff>(offset));
    if (!in.read(reinterpret_cast<char*>(tag), sizeof tag) || offset + 8 + le32(tag + 4) > size)
      throw InputError(path.string(), "truncated file (element at byte " + std::to_string(offset) +
                                          " runs past the end)");
    const std::uint32_t type = le32(tag), bytes = le32(tag + 4);
    std::string problem;
    if (type == kMiMatrix || type == kMiCompressed) {
      std::vector<std::uint8_t> head(
          std::min<std::uint32_t>(bytes, type == kMiMatrix ? kHeadWindow : kInflateWindow));
      in.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
      if (type == kMiMatrix) {
        problem = checkMatrixHeader(head, bytes);
      } else {
        const auto inner = inflatePrefix(head, kInflateWindow);
        if (!inner || inner->size() < 8) {
          problem = "corrupt compressed element";
        } else if (le32(inner->data()) == kMiMatrix) {
          const std::uint64_t inner_bytes = le32(inner->data() + 4);
          if (inner_bytes > kMaxInflation * std::uint64_t(bytes) + 4096)
            problem = "compressed element declares " + std::to_string(inner_bytes) + " bytes";
          else
            problem = checkMatrixHeader({inner->begin() + 8, inner->end()}, inner_bytes);
        }
      }
    }
    if (!problem.empty())
      throw InputError(path.string(),
                       "corrupt variable at byte " + std::to_string(offset) + ": " + problem);
    offset += 8 + bytes + (type == kMiMatrix ? (8 - bytes % 8) % 8 : 0);  // matrices pad to 8
  }
}

/// The declared element count and byte size of v, or nullopt when the product overflows.
std::optional<std::uintmax_t> declaredBytes(const matvar_t* v) {
  std::uintmax_t n = 1;
  for (int i = 0; i < v->rank; ++i) {
    const std::uintmax_t d = v->dims[i];
    if (d != 0 && n > std::numeric_limits<std::uintmax_t>::max() / d) return std::nullopt;
    n *= d;
  }
  const std::uintmax_t elem = std::max<std::uintmax_t>(1, Mat_SizeOfClass(v->class_type));
  if (n > std::numeric_limits<std::uintmax_t>::max() / elem) return std::nullopt;
  return n * elem;
}

}  // namespace

MatFile openMat(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path.string(), "no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path.string(), "is a directory");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size == 0) throw InputError(path.string(), "empty file");
  checkStructure(path, size);
  MatFile f(Mat_Open(path.string().c_str(), MAT_ACC_RDONLY));
  if (!f) throw InputError(path.string(), "not a readable MATLAB .mat file");
  return f;
}

MatVar readVariableInfo(mat_t* file, const std::filesystem::path& path, const char* name) {
  // Header first: a corrupt or hostile file can declare dimensions far beyond its size.
  MatVar info(Mat_VarReadInfo(file, name));
  if (info) {
    std::error_code ec;
    const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
    const std::optional<std::uintmax_t> bytes = declaredBytes(info.get());
    if (!bytes || ec || *bytes > kMaxInflation * file_bytes + 4096)
      throw InputError(path.string(), std::string("variable '") + name + "' declares " +
                                          shapeOf(info.get()) +
                                          " elements, more than the file can hold");
  }
  return info;
}

MatVar readVariable(mat_t* file, const std::filesystem::path& path, const char* name) {
  readVariableInfo(file, path, name);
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
