#pragma once
/// OpenCV's image codecs and video I/O (imgcodecs, videoio) through a module loaded on first
/// use, libukfpano_opencv_codecs.so (media/codecs/). Linked into a program, those two
/// libraries bring about 240 shared libraries (GDAL, FFmpeg, GStreamer, ...) whose symbols the
/// loader resolves at every start: 0.2 CPU-s, also for the starts that never read an image or
/// a video (`ukfpano estimate`, every refused command, every test process).
///
/// Only OpenCV's core types cross, and the two interfaces below, which the module implements
/// over cv::VideoCapture and cv::VideoWriter: nothing here links imgcodecs or videoio.
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>  // the CAP_ constants
#include <string>

namespace ukfpano::media::detail {

/// cv::VideoCapture's members that media uses.
class VideoCapture {
 public:
  virtual ~VideoCapture() = default;
  virtual bool isOpened() const = 0;
  virtual double get(int property) const = 0;
  virtual bool grab() = 0;
  virtual bool retrieve(cv::Mat& image) = 0;
};

/// cv::VideoWriter's members that media uses.
class VideoWriter {
 public:
  virtual ~VideoWriter() = default;
  virtual bool isOpened() const = 0;
  virtual void write(const cv::Mat& image) = 0;
  virtual void release() = 0;
};

/// The module's entry points. Each may throw cv::Exception, as the OpenCV call it wraps.
struct OpenCvCodecs {
  cv::Mat (*imread)(const std::string& path, int flags);
  /// An opened (or not: see isOpened()) capture.
  std::unique_ptr<VideoCapture> (*openCapture)(const std::string& path, int api);
  /// An opened (or not) writer.
  std::unique_ptr<VideoWriter> (*openWriter)(const std::string& path, int api, int fourcc,
                                             double fps, cv::Size size);
};

/// The name of the module's one exported function, versioned with OpenCvCodecs' layout.
inline constexpr const char* kOpenCvCodecsEntry = "ukfpano_opencv_codecs_v2";

/// The module's table, loaded on the first call (thread-safe) and kept to the end of the
/// process. Throws std::runtime_error naming the places it looked when it cannot load it.
const OpenCvCodecs& openCvCodecs();

/// FourCC code of four characters (cv::VideoWriter::fourcc, which lives in videoio).
constexpr int fourcc(char a, char b, char c, char d) {
  return int(unsigned(a) & 255u) | int((unsigned(b) & 255u) << 8) |
         int((unsigned(c) & 255u) << 16) | int((unsigned(d) & 255u) << 24);
}

}  // namespace ukfpano::media::detail
