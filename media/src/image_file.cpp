#include "ukfpano/media/image_file.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_ flags: the calls go through opencv_codecs.hpp
#include <opencv2/imgproc.hpp>

#include "extension.hpp"
#include "image_header.hpp"
#include "opencv_codecs.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/media/strip_writer.hpp"

namespace ukfpano::media {
namespace {

using detail::lowerExtension;

cv::Mat wrap(const Rgba8Image& img) {
  return cv::Mat(img.height, img.width, CV_8UC4, const_cast<std::uint8_t*>(img.pixels.data()));
}

}  // namespace

Rgba8Image readImage(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw io::InputError(path.string(), "no such file");
  readImageHeader(path);  // refuses what is not PNG/JPEG/TIFF or too large, before decoding
  cv::Mat img;
  try {
    img = detail::openCvCodecs().imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw io::InputError(path.string(), std::string("cannot decode: ") + e.what());
  }
  if (img.empty()) throw io::InputError(path.string(), "corrupt image data");
  if (img.depth() != CV_8U) img.convertTo(img, CV_8U, img.depth() == CV_16U ? 1.0 / 257.0 : 255.0);
  Rgba8Image out(img.cols, img.rows);
  cv::Mat rgba = wrap(out);
  switch (img.channels()) {
    case 1:
      cv::cvtColor(img, rgba, cv::COLOR_GRAY2RGBA);
      break;
    case 3:
      cv::cvtColor(img, rgba, cv::COLOR_BGR2RGBA);
      break;
    case 4:
      cv::cvtColor(img, rgba, cv::COLOR_BGRA2RGBA);
      break;
    default:
      throw io::InputError(path.string(),
                           "unsupported channel count " + std::to_string(img.channels()));
  }
  return out;
}

bool isSupportedImagePath(const std::filesystem::path& path) {
  const std::string e = lowerExtension(path);
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".tif" || e == ".tiff";
}

void writeImage(const std::filesystem::path& path, const Rgba8Image& image, int jpeg_quality,
                const std::string& xmp) {
  // libpng, libtiff and libjpeg directly, as the banded writes (which refuse the other types):
  // OpenCV cannot embed XMP, and loading its codecs module took 0.16-0.19 s
  // (docs/benchmarks.md, "Writing the panorama").
  StripWriter w(path, image.width, image.height, jpeg_quality, xmp);
  w.write(image);
  w.commit();
}

std::string photoSphereXmp(int width, int height) {
  const std::string w = std::to_string(width), h = std::to_string(height);
  return "<?xpacket begin=\"\xEF\xBB\xBF\" id=\"W5M0MpCehiHzreSzNTczkc9d\"?>\n"
         "<x:xmpmeta xmlns:x=\"adobe:ns:meta/\">\n"
         " <rdf:RDF xmlns:rdf=\"http://www.w3.org/1999/02/22-rdf-syntax-ns#\">\n"
         "  <rdf:Description rdf:about=\"\" "
         "xmlns:GPano=\"http://ns.google.com/photos/1.0/panorama/\"\n"
         "    GPano:ProjectionType=\"equirectangular\"\n"
         "    GPano:UsePanoramaViewer=\"True\"\n"
         "    GPano:FullPanoWidthPixels=\"" +
         w +
         "\"\n"
         "    GPano:FullPanoHeightPixels=\"" +
         h +
         "\"\n"
         "    GPano:CroppedAreaImageWidthPixels=\"" +
         w +
         "\"\n"
         "    GPano:CroppedAreaImageHeightPixels=\"" +
         h +
         "\"\n"
         "    GPano:CroppedAreaLeftPixels=\"0\"\n"
         "    GPano:CroppedAreaTopPixels=\"0\"/>\n"
         " </rdf:RDF>\n"
         "</x:xmpmeta>\n"
         "<?xpacket end=\"w\"?>";
}

Rgba8Image resizeArea(const Rgba8Image& image, int width, int height) {
  Rgba8Image out(width, height);
  cv::Mat dst = wrap(out);
  cv::resize(wrap(image), dst, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return out;
}

Rgba8Image crop(const Rgba8Image& image, int x, int y, int w, int h) {
  UKFPANO_ENSURE(x >= 0 && y >= 0 && w > 0 && h > 0 && x + w <= image.width &&
                 y + h <= image.height);
  Rgba8Image out(w, h);
  for (int r = 0; r < h; ++r) std::copy_n(image.at(x, y + r), std::size_t(w) * 4, out.at(0, r));
  return out;
}

double psnrWhereCovered(const Rgba8Image& image, const Rgba8Image& reference,
                        const Rgba8Image& mask) {
  UKFPANO_ENSURE(image.width == reference.width && image.height == reference.height);
  UKFPANO_ENSURE(image.width == mask.width && image.height == mask.height);
  double se = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < image.pixels.size(); i += 4) {
    if (mask.pixels[i + 3] == 0) continue;
    for (int c = 0; c < 3; ++c) {
      const double d = double(image.pixels[i + c]) - double(reference.pixels[i + c]);
      se += d * d;
    }
    n += 3;
  }
  if (n == 0 || se == 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / (se / double(n)));
}

}  // namespace ukfpano::media
