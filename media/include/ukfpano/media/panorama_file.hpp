#pragma once
/// A panorama image file as the stitcher's RowSink: written band by band as the rows arrive,
/// whole or in bands (StripWriter). Equirectangular JPEGs carry Photo Sphere XMP, so that
/// 360-degree viewers open them as a sphere.
#include <filesystem>
#include <optional>
#include <string>

#include "ukfpano/media/strip_writer.hpp"
#include "ukfpano/render/stitch.hpp"

namespace ukfpano::media {

/// Photo Sphere XMP for an equirectangular panorama, else "".
std::string panoramaXmp(const render::PanoramaSpec& pano);

class PanoramaFile final : public render::RowSink {
 public:
  /// Throws io::InputError for an unsupported extension (isSupportedImagePath).
  PanoramaFile(std::filesystem::path path, const render::PanoramaSpec& pano, int jpeg_quality = 92);
  void write(const Rgba8Image& rows) override;
  /// After the last rows: the file appears (nothing is left behind without it).
  void commit();

 private:
  std::filesystem::path path_;
  render::PanoramaSpec pano_;
  int jpeg_quality_;
  std::optional<StripWriter> strips_;
};

}  // namespace ukfpano::media
