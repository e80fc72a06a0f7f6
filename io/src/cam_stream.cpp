#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>

#include "cam_layout.hpp"
#include "mat_file.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/errors.hpp"

namespace ukfpano::io {
namespace {

using namespace mat5;

/// Compressed bytes read from the file at a time.
constexpr std::size_t kInputChunk = 1u << 20;

/// The contents of one top-level element, front to back: inflated (miCOMPRESSED) or as stored
/// (miMATRIX). Returns false when the element ends first; throws InputError on corrupt data.
class ElementReader {
 public:
  ElementReader(const std::filesystem::path& path, std::uint64_t offset, std::uint32_t bytes,
                bool compressed)
      : path_(path), in_(path, std::ios::binary), left_(bytes), compressed_(compressed) {
    in_.seekg(std::streamoff(offset));
    if (compressed_ && inflateInit(&z_) != Z_OK)
      throw InputError(path.string(), "cannot start zlib");
  }
  ~ElementReader() {
    if (compressed_) inflateEnd(&z_);
  }
  ElementReader(const ElementReader&) = delete;
  ElementReader& operator=(const ElementReader&) = delete;

  /// `what` names the data in the error ("frame 12 of 'cam'").
  bool read(std::uint8_t* dst, std::size_t n, const std::string& what) {
    if (!compressed_) {
      if (n > left_) return false;
      in_.read(reinterpret_cast<char*>(dst), std::streamsize(n));
      left_ -= n;
      return bool(in_);
    }
    z_.next_out = dst;
    z_.avail_out = uInt(n);
    while (z_.avail_out > 0) {
      if (z_.avail_in == 0) {
        if (ended_ || left_ == 0) return false;
        const std::size_t take = std::min<std::uint64_t>(kInputChunk, left_);
        chunk_.resize(take);
        in_.read(reinterpret_cast<char*>(chunk_.data()), std::streamsize(take));
        if (!in_) return false;
        left_ -= take;
        z_.next_in = chunk_.data();
        z_.avail_in = uInt(take);
      }
      const int r = inflate(&z_, Z_NO_FLUSH);
      if (r == Z_STREAM_END) {
        ended_ = true;
        return z_.avail_out == 0;
      }
      if (r != Z_OK && r != Z_BUF_ERROR)
        throw InputError(path_.string(), "corrupt compressed data in " + what + " (zlib: " +
                                             (z_.msg ? z_.msg : std::to_string(r)) + ")");
    }
    return true;
  }

  bool skip(std::size_t n, const std::string& what) {
    std::vector<std::uint8_t> sink(std::min<std::size_t>(n, kInputChunk));
    while (n > 0) {
      const std::size_t k = std::min(n, sink.size());
      if (!read(sink.data(), k, what)) return false;
      n -= k;
    }
    return true;
  }

 private:
  std::filesystem::path path_;
  std::ifstream in_;
  std::uint64_t left_;  ///< element bytes not yet read from the file
  bool compressed_;
  bool ended_ = false;
  z_stream z_{};
  std::vector<std::uint8_t> chunk_;
};

/// A sub-element tag of a matrix: its type and byte count; a small element keeps its (at most
/// four) bytes of data in the tag.
struct SubTag {
  std::uint32_t type = 0, bytes = 0;
  bool small = false;
  std::array<std::uint8_t, 4> inline_data{};
};

std::optional<SubTag> readSubTag(ElementReader& r, const std::string& what) {
  std::array<std::uint8_t, 8> t{};
  if (!r.read(t.data(), t.size(), what)) return std::nullopt;
  SubTag tag;
  const std::uint32_t t0 = le32(t.data());
  tag.small = (t0 >> 16) != 0;
  tag.type = tag.small ? t0 & 0xFFFF : t0;
  tag.bytes = tag.small ? t0 >> 16 : le32(t.data() + 4);
  std::copy_n(t.begin() + 4, 4, tag.inline_data.begin());
  return tag;
}

/// The data of a sub-element whose tag was read, padding to 8 bytes consumed.
std::optional<std::vector<std::uint8_t>> readSubData(ElementReader& r, const SubTag& tag,
                                                     const std::string& what) {
  if (tag.small)
    return std::vector<std::uint8_t>(
        tag.inline_data.begin(), tag.inline_data.begin() + std::min<std::uint32_t>(tag.bytes, 4));
  std::vector<std::uint8_t> data(tag.bytes);
  if (!r.read(data.data(), data.size(), what) || !r.skip((8 - tag.bytes % 8) % 8, what))
    return std::nullopt;
  return data;
}

/// Reads a matrix's header (array flags, dimensions, name) and, when it is `cam`, the tag of
/// its real data: true when the reader then stands at the first of `data_bytes` plain uint8
/// bytes of a real array.
bool atCamData(ElementReader& r, std::uint64_t data_bytes, const std::string& what) {
  const auto flags_tag = readSubTag(r, what);
  if (!flags_tag) return false;
  const auto flags = readSubData(r, *flags_tag, what);
  constexpr std::uint8_t kComplexFlag = 0x08;  // second byte of the first flags word
  if (!flags || flags->size() < 2 || ((*flags)[1] & kComplexFlag)) return false;
  const auto dims_tag = readSubTag(r, what);
  if (!dims_tag || !readSubData(r, *dims_tag, what)) return false;
  const auto name_tag = readSubTag(r, what);
  if (!name_tag) return false;
  const auto name = readSubData(r, *name_tag, what);
  if (!name || std::string(name->begin(), name->end()) != "cam") return false;
  const auto data_tag = readSubTag(r, what);
  return data_tag && !data_tag->small && data_tag->type == kMiUint8 &&
         data_tag->bytes == data_bytes;
}

/// A reader at the first data byte of `cam`, or nullptr when its element is not laid out as
/// plain uint8 data (the file's structure was checked by openMat: every element fits in it).
std::unique_ptr<ElementReader> findCamData(const std::filesystem::path& path,
                                           std::uint64_t data_bytes) {
  const std::uintmax_t size = std::filesystem::file_size(path);
  std::ifstream in(path, std::ios::binary);
  const std::string what = "'cam'";
  for (std::uintmax_t offset = 128; offset + 8 <= size;) {
    std::array<std::uint8_t, 8> tag{};
    in.seekg(std::streamoff(offset));
    if (!in.read(reinterpret_cast<char*>(tag.data()), tag.size())) return nullptr;
    const std::uint32_t type = le32(tag.data()), bytes = le32(tag.data() + 4);
    if (type == kMiCompressed || type == kMiMatrix) {
      auto r = std::make_unique<ElementReader>(path, offset + 8, bytes, type == kMiCompressed);
      std::array<std::uint8_t, 8> inner{};
      // A compressed element holds one tagged element: a matrix for a variable.
      const bool is_matrix = type == kMiMatrix || (r->read(inner.data(), inner.size(), what) &&
                                                   le32(inner.data()) == kMiMatrix);
      if (is_matrix && atCamData(*r, data_bytes, what)) return r;
    }
    offset += 8 + bytes + (type == kMiMatrix ? (8 - bytes % 8) % 8 : 0);  // matrices pad to 8
  }
  return nullptr;
}

}  // namespace

struct CameraFileStream::Impl {
  std::filesystem::path path;
  CamShape shape;
  std::vector<double> ts;
  std::size_t next_frame = 0;
  std::unique_ptr<ElementReader> reader;  ///< at the next frame's stored bytes
  std::optional<FrameStack> whole;        ///< when `cam` could not be streamed
  std::vector<std::uint8_t> stored;       ///< one frame as stored
};

CameraFileStream::CameraFileStream(const std::filesystem::path& path)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.path = path;
  {
    MatFile file = openMat(path);
    const MatVar info = readVariableInfo(file.get(), path, "cam");
    s.ts = readTimestamps(file.get(), path);
    if (info && info->class_type == MAT_C_UINT8 && !info->isComplex) {
      s.shape = checkCamShape(info.get(), path, s.ts.size());
      s.reader = findCamData(path, std::uint64_t(s.shape.frames) * s.shape.storedFrameBytes());
    }
  }
  if (!s.reader) {
    // Other storage types, or a variable matio reads in ways not mirrored here: read whole,
    // with the whole-file reader's checks and messages.
    s.whole = loadCameraFile(path);
    s.shape = {.height = std::size_t(s.whole->height),
               .width = std::size_t(s.whole->width),
               .frames = s.whole->count()};
    return;
  }
  s.stored.resize(s.shape.storedFrameBytes());
}

CameraFileStream::~CameraFileStream() = default;

int CameraFileStream::width() const { return int(impl_->shape.width); }
int CameraFileStream::height() const { return int(impl_->shape.height); }
const std::vector<double>& CameraFileStream::timestamps() const { return impl_->ts; }

FrameStack CameraFileStream::next(std::size_t max_frames) {
  UKFPANO_ENSURE(max_frames > 0);
  Impl& s = *impl_;
  FrameStack batch;
  batch.width = width();
  batch.height = height();
  const std::size_t n = std::min(max_frames, s.shape.frames - s.next_frame);
  batch.ts.assign(s.ts.begin() + std::ptrdiff_t(s.next_frame),
                  s.ts.begin() + std::ptrdiff_t(s.next_frame + n));
  if (s.whole) {
    batch.rgba.assign(s.whole->frame(s.next_frame),
                      s.whole->frame(s.next_frame) + n * batch.frameBytes());
    s.next_frame += n;
    return batch;
  }
  batch.rgba.resize(n * batch.frameBytes());
  for (std::size_t i = 0; i < n; ++i, ++s.next_frame) {
    const std::string what = "frame " + std::to_string(s.next_frame) + " of " +
                             std::to_string(s.shape.frames) + " of 'cam'";
    if (!s.reader->read(s.stored.data(), s.stored.size(), what))
      throw InputError(s.path.string(), "truncated data: " + what + " ends early");
    planarToRgba(s.stored.data(), s.shape, batch.frame(i));
  }
  return batch;
}

}  // namespace ukfpano::io
