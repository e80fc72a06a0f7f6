// Usage: long_video SHORT.mat LONG.mp4 K (docs/benchmarks.md, "Streaming"); not built by CMake:
// g++ -std=c++20 -O2 -Icore/include -Iio/include -Ifilter/include -Ibuild/filter/include \
//   -isystem /usr/include/eigen3 -isystem /usr/include/opencv4 bench/streaming/long_video.cpp \
//   build/io/libukfpano_io.a build/filter/libukfpano_filter.a -lmatio -lopencv_videoio \
//   -lopencv_imgproc -lopencv_core -lz
// Long test video from a camera file: frame j of K is source frame round(j (n-1)/(K-1)), at fps
// chosen so that the video spans the source's time range.
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "ukfpano/io/cam_file.hpp"
int main(int argc, char** argv) {
  const std::size_t K = std::stoul(argv[3]);
  ukfpano::FrameStack all;
  {
    ukfpano::io::CameraFileStream s(argv[1]);
    all = s.next(100000);
  }
  const std::size_t n = all.count();
  const double span = all.ts.back() - all.ts.front();
  const double fps = std::floor(double(K - 1) / span);  // integer: MPEG-4 time bases
  cv::VideoWriter w(argv[2], cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps,
                    cv::Size(all.width, all.height));
  if (!w.isOpened()) return 1;
  cv::Mat bgr;
  for (std::size_t j = 0; j < K; ++j) {
    const std::size_t k = std::size_t(std::lround(double(j) * double(n - 1) / double(K - 1)));
    cv::Mat rgba(all.height, all.width, CV_8UC4, all.frame(k));
    cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
    w.write(bgr);
  }
  std::printf("fps %.6f t0 %.6f\n", fps, all.ts.front());
}
