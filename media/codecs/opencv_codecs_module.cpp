// The module behind media::detail::openCvCodecs(): OpenCV's imgcodecs and videoio, linked
// here only (see src/opencv_codecs.hpp for why).
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "../src/opencv_codecs.hpp"

namespace {

using ukfpano::media::detail::OpenCvCodecs;

cv::Mat imread(const std::string& path, int flags) { return cv::imread(path, flags); }

class Capture final : public ukfpano::media::detail::VideoCapture {
 public:
  Capture(const std::string& path, int api) { capture_.open(path, api); }
  bool isOpened() const override { return capture_.isOpened(); }
  double get(int property) const override { return capture_.get(property); }
  bool grab() override { return capture_.grab(); }
  bool retrieve(cv::Mat& image) override { return capture_.retrieve(image); }

 private:
  cv::VideoCapture capture_;
};

class Writer final : public ukfpano::media::detail::VideoWriter {
 public:
  Writer(const std::string& path, int api, int fourcc, double fps, cv::Size size) {
    writer_.open(path, api, fourcc, fps, size);
  }
  bool isOpened() const override { return writer_.isOpened(); }
  void write(const cv::Mat& image) override { writer_.write(image); }
  void release() override { writer_.release(); }

 private:
  cv::VideoWriter writer_;
};

std::unique_ptr<ukfpano::media::detail::VideoCapture> openCapture(const std::string& path,
                                                                  int api) {
  return std::make_unique<Capture>(path, api);
}

std::unique_ptr<ukfpano::media::detail::VideoWriter> openWriter(const std::string& path, int api,
                                                                int fourcc, double fps,
                                                                cv::Size size) {
  return std::make_unique<Writer>(path, api, fourcc, fps, size);
}

}  // namespace

extern "C" __attribute__((visibility("default"))) const OpenCvCodecs* ukfpano_opencv_codecs_v2() {
  static const OpenCvCodecs table{imread, openCapture, openWriter};
  return &table;
}
