#pragma once
/// Image files written a band of rows at a time, for panoramas too large to hold in memory
/// (32768 x 16384 RGBA is 2 GiB). PNG (libpng), TIFF (libtiff, deflate) or JPEG (libjpeg), by
/// extension. The file appears only on commit(): it is written to a temporary beside the
/// target and renamed, so a failed render leaves nothing behind.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "ukfpano/core/image.hpp"

namespace ukfpano::media {

class StripWriter {
 public:
  /// Throws io::InputError if the type is unsupported or the file cannot be created.
  /// `xmp`: an XMP packet embedded in JPEG files (APP1), ignored for the other types.
  StripWriter(const std::filesystem::path& path, int width, int height, int jpeg_quality = 92,
              const std::string& xmp = "");
  ~StripWriter();  ///< removes the temporary unless committed
  StripWriter(const StripWriter&) = delete;
  StripWriter& operator=(const StripWriter&) = delete;

  /// Appends the rows of `band` (width must match); rows arrive top to bottom.
  void write(const Rgba8Image& band);
  /// After the last row: finishes the file and renames it into place.
  void commit();

  struct Encoder;

 private:
  std::filesystem::path path_, tmp_;
  int width_, height_, rows_written_ = 0;
  bool committed_ = false;
  std::unique_ptr<Encoder> encoder_;
};

}  // namespace ukfpano::media
