#include "ukfpano/media/video_file.hpp"

#include <unistd.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "opencv_codecs.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/io/errors.hpp"

namespace ukfpano::media {

struct VideoFile::Impl {
  std::filesystem::path path, tmp;
  int width, height;
  std::unique_ptr<detail::VideoWriter> writer;
  cv::Mat bgr, resized;
  bool closed = false;
};

VideoFile::VideoFile(const std::filesystem::path& path, int width, int height, double fps)
    : impl_(std::make_unique<Impl>()) {
  UKFPANO_ENSURE(width > 0 && height > 0 && fps > 0);
  std::string ext = path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  int fourcc;
  if (ext == ".mp4" || ext == ".m4v" || ext == ".mov")
    fourcc = detail::fourcc('m', 'p', '4', 'v');
  else if (ext == ".avi")
    fourcc = detail::fourcc('M', 'J', 'P', 'G');
  else
    throw io::InputError(path.string(), "unsupported video type (use .mp4 or .avi)");
  impl_->path = path;
  // The temporary keeps the extension: OpenCV picks the container from it.
  impl_->tmp =
      path.parent_path() / (path.stem().string() + ".tmp." + std::to_string(::getpid()) + ext);
  impl_->width = width;
  impl_->height = height;
  impl_->writer = detail::openCvCodecs().openWriter(impl_->tmp.string(), cv::CAP_FFMPEG, fourcc,
                                                    fps, cv::Size(width, height));
  if (!impl_->writer->isOpened())
    throw io::InputError(path.string(),
                         "cannot open a video writer (OpenCV without FFmpeg, or "
                         "the folder is not writable)");
}

VideoFile::~VideoFile() {
  if (!impl_->closed) {
    impl_->writer->release();
    std::error_code ec;
    std::filesystem::remove(impl_->tmp, ec);
  }
}

void VideoFile::write(const Rgba8Image& frame) {
  const cv::Mat rgba(frame.height, frame.width, CV_8UC4,
                     const_cast<std::uint8_t*>(frame.pixels.data()));
  cv::cvtColor(rgba, impl_->bgr, cv::COLOR_RGBA2BGR);
  if (frame.width != impl_->width || frame.height != impl_->height) {
    cv::resize(impl_->bgr, impl_->resized, cv::Size(impl_->width, impl_->height), 0, 0,
               cv::INTER_AREA);
    impl_->writer->write(impl_->resized);
  } else {
    impl_->writer->write(impl_->bgr);
  }
  ++frames_;
}

void VideoFile::close() {
  impl_->writer->release();
  std::error_code ec;
  std::filesystem::rename(impl_->tmp, impl_->path, ec);
  if (ec) throw io::InputError(impl_->path.string(), "cannot rename into place: " + ec.message());
  impl_->closed = true;
}

}  // namespace ukfpano::media
