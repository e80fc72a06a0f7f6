#include "image_header.hpp"

#include <tiffio.h>

#include <array>
#include <cstdint>
#include <fstream>
#include <memory>
#include <vector>

#include "ukfpano/io/errors.hpp"

namespace ukfpano::media {
namespace {

std::uint32_t bigEndian(const std::uint8_t* p, int bytes) {
  std::uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

ImageHeader pngHeader(const std::vector<std::uint8_t>& d, const std::string& name) {
  // Signature (8), IHDR length (4) and type (4), then width and height, big-endian.
  if (d.size() < 24 || bigEndian(&d[12], 4) != 0x49484452u)
    throw io::InputError(name, "PNG without an IHDR header");
  return {bigEndian(&d[16], 4), bigEndian(&d[20], 4)};
}

ImageHeader jpegHeader(const std::vector<std::uint8_t>& d, const std::string& name) {
  std::size_t i = 2;  // after SOI
  while (i + 4 <= d.size()) {
    if (d[i] != 0xFF) {  // stray bytes before a marker: libjpeg skips them, and so do we
      ++i;
      continue;
    }
    const std::uint8_t m = d[i + 1];
    if (m == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (m == 0x01 || (m >= 0xD0 && m <= 0xD8)) {  // markers without a length
      i += 2;
      continue;
    }
    if (m == 0xD9 || m == 0xDA) break;  // end of image or scan data before any frame header
    const std::uint32_t length = bigEndian(&d[i + 2], 2);
    if (length < 2) throw io::InputError(name, "JPEG segment with length < 2");
    const bool frame = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (frame) {
      if (i + 9 > d.size()) break;
      return {bigEndian(&d[i + 7], 2), bigEndian(&d[i + 5], 2)};
    }
    i += 2 + length;
  }
  throw io::InputError(name, "JPEG without a frame header");
}

ImageHeader tiffHeader(const std::filesystem::path& path) {
  // libtiff reports through global handlers; the caller's error message is ours.
  const TIFFErrorHandler old_error = TIFFSetErrorHandler(nullptr);
  const TIFFErrorHandler old_warning = TIFFSetWarningHandler(nullptr);
  struct Restore {
    TIFFErrorHandler e, w;
    ~Restore() {
      TIFFSetErrorHandler(e);
      TIFFSetWarningHandler(w);
    }
  } restore{old_error, old_warning};
  std::unique_ptr<TIFF, void (*)(TIFF*)> tif(TIFFOpen(path.c_str(), "r"), TIFFClose);
  std::uint32_t w = 0, h = 0;
  if (!tif || !TIFFGetField(tif.get(), TIFFTAG_IMAGEWIDTH, &w) ||
      !TIFFGetField(tif.get(), TIFFTAG_IMAGELENGTH, &h))
    throw io::InputError(path.string(), "TIFF without a readable first image directory");
  return {w, h};
}

}  // namespace

ImageHeader readImageHeader(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io::InputError(path.string(), "cannot open");
  // Headers the three formats need fit well in 64 KiB unless a JPEG carries large metadata
  // segments before its frame header; read up to 1 MiB for that case.
  std::vector<std::uint8_t> d(1 << 20);
  in.read(reinterpret_cast<char*>(d.data()), std::streamsize(d.size()));
  d.resize(std::size_t(in.gcount()));
  const std::string name = path.string();
  constexpr std::array<std::uint8_t, 8> kPng = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  ImageHeader h;
  if (d.size() >= 8 && std::equal(kPng.begin(), kPng.end(), d.begin()))
    h = pngHeader(d, name);
  else if (d.size() >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF)
    h = jpegHeader(d, name);
  else if (d.size() >= 4 && ((d[0] == 'I' && d[1] == 'I' && d[2] == 42 && d[3] == 0) ||
                             (d[0] == 'M' && d[1] == 'M' && d[2] == 0 && d[3] == 42) ||
                             (d[0] == 'I' && d[1] == 'I' && d[2] == 43 && d[3] == 0) ||
                             (d[0] == 'M' && d[1] == 'M' && d[2] == 0 && d[3] == 43)))
    h = tiffHeader(path);
  else
    throw io::InputError(name, d.empty() ? "empty file" : "not a PNG, JPEG or TIFF file");
  if (h.width == 0 || h.height == 0)
    throw io::InputError(name, "image header declares a zero size");
  if (h.width * h.height > kMaxImagePixels)
    throw io::InputError(name, "image header declares " + std::to_string(h.width) + " x " +
                                   std::to_string(h.height) + " pixels, over the limit of " +
                                   std::to_string(kMaxImagePixels) + " (16384 x 8192)");
  return h;
}

}  // namespace ukfpano::media
