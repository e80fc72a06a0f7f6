#include "ukfpano/media/strip_writer.hpp"

#include <jpeglib.h>
#include <png.h>
#include <tiffio.h>
#include <unistd.h>

#include <csetjmp>
#include <cstdio>
#include <vector>

#include "extension.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/io/errors.hpp"

namespace ukfpano::media {
namespace {

using detail::lowerExtension;

}  // namespace

/// One encoder per format; each reports failure by returning false (the C libraries' errors
/// are caught at this boundary, never thrown through them).
struct StripWriter::Encoder {
  virtual ~Encoder() = default;
  virtual bool row(const std::uint8_t* rgba) = 0;
  virtual bool finish() = 0;
};

namespace {

class PngEncoder : public StripWriter::Encoder {
 public:
  PngEncoder(FILE* f, int w, int h) : file_(f) {
    png_ = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    info_ = png_ ? png_create_info_struct(png_) : nullptr;
    if (!info_ || setjmp(png_jmpbuf(png_))) {
      ok_ = false;
      return;
    }
    png_init_io(png_, file_);
    png_set_IHDR(png_, info_, png_uint_32(w), png_uint_32(h), 8, PNG_COLOR_TYPE_RGBA,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    // The SUB filter alone at zlib level 1: the fastest of the settings measured, for files a
    // few per cent larger (docs/benchmarks.md, "Writing the panorama").
    png_set_filter(png_, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
    png_set_compression_level(png_, 1);
    png_write_info(png_, info_);
  }
  ~PngEncoder() override {
    png_destroy_write_struct(&png_, &info_);
    std::fclose(file_);
  }
  bool row(const std::uint8_t* rgba) override {
    if (!ok_ || setjmp(png_jmpbuf(png_))) return ok_ = false;
    png_write_row(png_, rgba);
    return true;
  }
  bool finish() override {
    if (!ok_ || setjmp(png_jmpbuf(png_))) return ok_ = false;
    png_write_end(png_, nullptr);
    return std::fflush(file_) == 0;
  }
  bool ok() const { return ok_; }

 private:
  FILE* file_;
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
  bool ok_ = true;
};

class TiffEncoder : public StripWriter::Encoder {
 public:
  TiffEncoder(const std::filesystem::path& tmp, int w, int h) {
    const bool big = std::uint64_t(w) * std::uint64_t(h) * 4 > (std::uint64_t(1) << 31);
    tiff_ = TIFFOpen(tmp.c_str(), big ? "w8" : "w");
    if (!tiff_) return;
    const std::uint16_t extra = EXTRASAMPLE_UNASSALPHA;
    TIFFSetField(tiff_, TIFFTAG_IMAGEWIDTH, std::uint32_t(w));
    TIFFSetField(tiff_, TIFFTAG_IMAGELENGTH, std::uint32_t(h));
    TIFFSetField(tiff_, TIFFTAG_SAMPLESPERPIXEL, 4);
    TIFFSetField(tiff_, TIFFTAG_BITSPERSAMPLE, 8);
    TIFFSetField(tiff_, TIFFTAG_EXTRASAMPLES, 1, &extra);
    TIFFSetField(tiff_, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_RGB);
    TIFFSetField(tiff_, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(tiff_, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
    TIFFSetField(tiff_, TIFFTAG_ROWSPERSTRIP, 16);
  }
  ~TiffEncoder() override {
    if (tiff_) TIFFClose(tiff_);
  }
  bool row(const std::uint8_t* rgba) override {
    return tiff_ && TIFFWriteScanline(tiff_, const_cast<std::uint8_t*>(rgba), row_++, 0) == 1;
  }
  bool finish() override {
    if (!tiff_) return false;
    const bool ok = TIFFFlush(tiff_) == 1;
    TIFFClose(tiff_);
    tiff_ = nullptr;
    return ok;
  }
  bool ok() const { return tiff_ != nullptr; }

 private:
  TIFF* tiff_ = nullptr;
  std::uint32_t row_ = 0;
};

struct JpegErrorJump {
  jpeg_error_mgr base;
  std::jmp_buf jump;
};

class JpegEncoder : public StripWriter::Encoder {
 public:
  JpegEncoder(FILE* f, int w, int h, int quality, const std::string& xmp)
      : file_(f), rgb_(std::size_t(w) * 3) {
    cinfo_.err = jpeg_std_error(&err_.base);
    err_.base.error_exit = [](j_common_ptr c) {
      std::longjmp(reinterpret_cast<JpegErrorJump*>(c->err)->jump, 1);
    };
    if (setjmp(err_.jump)) {
      ok_ = false;
      return;
    }
    jpeg_create_compress(&cinfo_);
    created_ = true;
    jpeg_stdio_dest(&cinfo_, file_);
    cinfo_.image_width = JDIMENSION(w);
    cinfo_.image_height = JDIMENSION(h);
    cinfo_.input_components = 3;
    cinfo_.in_color_space = JCS_RGB;
    jpeg_set_defaults(&cinfo_);
    jpeg_set_quality(&cinfo_, quality, TRUE);
    jpeg_start_compress(&cinfo_, TRUE);
    if (!xmp.empty()) {
      // XMP in JPEG: an APP1 segment of the namespace URI, a NUL, then the packet (XMP spec
      // part 3, 1.1.3); one segment holds at most 65533 bytes.
      static constexpr char kNamespace[] = "http://ns.adobe.com/xap/1.0/";
      std::string segment(kNamespace, sizeof kNamespace);  // includes the NUL
      segment += xmp;
      if (segment.size() <= 65533)
        jpeg_write_marker(&cinfo_, JPEG_APP0 + 1, reinterpret_cast<const JOCTET*>(segment.data()),
                          static_cast<unsigned>(segment.size()));
    }
  }
  ~JpegEncoder() override {
    if (created_) jpeg_destroy_compress(&cinfo_);
    std::fclose(file_);
  }
  bool row(const std::uint8_t* rgba) override {
    if (!ok_ || setjmp(err_.jump)) return ok_ = false;
    for (std::size_t i = 0; i < rgb_.size() / 3; ++i)
      for (int c = 0; c < 3; ++c) rgb_[i * 3 + c] = rgba[i * 4 + c];
    JSAMPROW r = rgb_.data();
    jpeg_write_scanlines(&cinfo_, &r, 1);
    return true;
  }
  bool finish() override {
    if (!ok_ || setjmp(err_.jump)) return ok_ = false;
    jpeg_finish_compress(&cinfo_);
    return std::fflush(file_) == 0;
  }
  bool ok() const { return ok_; }

 private:
  FILE* file_;
  jpeg_compress_struct cinfo_{};
  JpegErrorJump err_{};
  std::vector<std::uint8_t> rgb_;
  bool created_ = false;
  bool ok_ = true;
};

}  // namespace

StripWriter::StripWriter(const std::filesystem::path& path, int width, int height, int jpeg_quality,
                         const std::string& xmp)
    : path_(path), width_(width), height_(height) {
  UKFPANO_ENSURE(width > 0 && height > 0);
  const std::string ext = lowerExtension(path);
  tmp_ = path;
  tmp_ += ".tmp." + std::to_string(::getpid());
  auto openFile = [&] {
    FILE* f = std::fopen(tmp_.c_str(), "wb");
    if (!f) throw io::InputError(path_.string(), "cannot create file");
    return f;
  };
  if (ext == ".png") {
    auto e = std::make_unique<PngEncoder>(openFile(), width, height);
    if (e->ok()) encoder_ = std::move(e);
  } else if (ext == ".tif" || ext == ".tiff") {
    auto e = std::make_unique<TiffEncoder>(tmp_, width, height);
    if (e->ok()) encoder_ = std::move(e);
  } else if (ext == ".jpg" || ext == ".jpeg") {
    if (width > 65500 || height > 65500)
      throw io::InputError(path_.string(), "JPEG is limited to 65500 pixels a side");
    auto e = std::make_unique<JpegEncoder>(openFile(), width, height, jpeg_quality, xmp);
    if (e->ok()) encoder_ = std::move(e);
  } else {
    throw io::InputError(path_.string(), "unsupported image type (use .png, .jpg or .tif)");
  }
  if (!encoder_) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
    throw io::InputError(path_.string(), "cannot start the image encoder");
  }
}

StripWriter::~StripWriter() {
  encoder_.reset();
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void StripWriter::write(const Rgba8Image& band) {
  UKFPANO_ENSURE(band.width == width_ && rows_written_ + band.height <= height_);
  for (int y = 0; y < band.height; ++y)
    if (!encoder_->row(band.at(0, y)))
      throw io::InputError(path_.string(), "cannot write image rows (disk full?)");
  rows_written_ += band.height;
}

void StripWriter::commit() {
  UKFPANO_ENSURE(rows_written_ == height_ && !committed_);
  if (!encoder_->finish()) throw io::InputError(path_.string(), "cannot finish the image file");
  encoder_.reset();
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) throw io::InputError(path_.string(), "cannot rename into place: " + ec.message());
  committed_ = true;
}

}  // namespace ukfpano::media
