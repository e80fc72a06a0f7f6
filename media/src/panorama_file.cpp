#include "ukfpano/media/panorama_file.hpp"

#include <utility>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/media/image_file.hpp"

namespace ukfpano::media {

std::string panoramaXmp(const render::PanoramaSpec& pano) {
  return pano.projection == render::Projection::kEquirect ? photoSphereXmp(pano.width, pano.height)
                                                          : std::string();
}

PanoramaFile::PanoramaFile(std::filesystem::path path, const render::PanoramaSpec& pano,
                           int jpeg_quality)
    : path_(std::move(path)), pano_(pano), jpeg_quality_(jpeg_quality) {
  if (!isSupportedImagePath(path_))
    throw io::InputError(path_.string(), "unsupported output type (use .png, .jpg or .tif)");
}

void PanoramaFile::write(const Rgba8Image& rows) {
  UKFPANO_ENSURE(rows.width == pano_.width);
  if (!strips_)
    strips_.emplace(path_, pano_.width, pano_.height, jpeg_quality_, panoramaXmp(pano_));
  strips_->write(rows);
}

void PanoramaFile::commit() {
  if (strips_) strips_->commit();
}

}  // namespace ukfpano::media
