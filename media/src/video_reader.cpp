#include <cmath>
#include <cstdlib>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <string>
#include <vector>

#include "frame_readers.hpp"
#include "opencv_codecs.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/mp4_video.hpp"

namespace ukfpano::media {
namespace {

/// OpenCV's FFmpeg reader fails an occasional grab() mid-stream (it gives up after a run of
/// packets from other tracks, such as GoPro telemetry) and succeeds on the next call without
/// losing a frame; this many failures in a row is the end of the stream.
constexpr int kMaxFailedGrabs = 8;

/// Beyond this, FFmpeg's frame count is a sentinel, not a count (raw streams report ~1e18).
constexpr double kMaxDeclaredFrames = 1e8;

/// AVI's frame count comes from its index (idx1), so fewer decoded frames means a truncated or
/// corrupt file; MKV and WebM estimate it from the duration. (MP4/MOV: the sample tables.)
bool isAvi(const std::filesystem::path& path) {
  std::string e = path.extension().string();
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e == ".avi";
}

/// Frame times: an MP4/QuickTime file's own sample tables (io::mp4VideoFrameTimes) where there
/// are any, else OpenCV's CAP_PROP_POS_MSEC. Decodes one frame ahead of what it hands out:
/// with POS_MSEC, frame 0's time needs frame 1's (see next()).
class VideoReader final : public FrameReader {
 public:
  explicit VideoReader(const std::filesystem::path& path)
      : path_(path), container_times_(io::mp4VideoFrameTimes(path)) {
    // FFmpeg's own log lines ("moov atom not found") would precede our one error line; a
    // user's OPENCV_FFMPEG_LOGLEVEL still wins.
    ::setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", 0);
    try {
      capture_ = detail::openCvCodecs().openCapture(path.string(), cv::CAP_FFMPEG);
    } catch (const cv::Exception& e) {
      throw io::InputError(path.string(), std::string("cannot open as video: ") + e.what());
    }
    if (!capture_->isOpened())
      throw io::InputError(path.string(),
                           "cannot be opened as a video (truncated, corrupt, or not a video; "
                           "camera inputs: .mat, an image folder, a video file)");
    width_ = int(capture_->get(cv::CAP_PROP_FRAME_WIDTH));
    height_ = int(capture_->get(cv::CAP_PROP_FRAME_HEIGHT));
    const double count = capture_->get(cv::CAP_PROP_FRAME_COUNT);
    if (width_ <= 0 || height_ <= 0) throw io::InputError(path.string(), "video has no frame size");
    // A raw stream (.h264, .mjpeg) has no container: FFmpeg reports no frame count and no
    // presentation times, so its frames cannot be placed on the IMU's clock.
    if (!(count >= 1 && count <= kMaxDeclaredFrames))
      throw io::InputError(path.string(),
                           "the container declares no frames or timestamps (a raw stream? "
                           "remux it into MP4, MOV, MKV or AVI)");
    declared_ = std::size_t(count);
    exact_count_ = isAvi(path);
    if (container_times_) {
      declared_ = container_times_->size();
      exact_count_ = true;
    }
    decodeAhead();
  }

  int width() const override { return width_; }
  int height() const override { return height_; }
  std::size_t declaredCount() const override { return declared_; }

  FrameStack next(std::size_t max_frames) override {
    UKFPANO_ENSURE(max_frames > 0);
    FrameStack batch;
    batch.width = width_;
    batch.height = height_;
    const std::size_t left = declared_ > handed_out_ ? declared_ - handed_out_ : 1;
    batch.rgba.reserve(std::min(max_frames, left) * batch.frameBytes());
    while (batch.count() < max_frames && has_ahead_) {
      if (container_times_ && handed_out_ >= container_times_->size())
        throw io::InputError(path_.string(), "decodes more frames than its sample table lists (" +
                                                 std::to_string(container_times_->size()) + ")");
      double t = container_times_ ? (*container_times_)[handed_out_] : ahead_t_;
      batch.rgba.resize((batch.count() + 1) * batch.frameBytes());
      cv::Mat rgba(height_, width_, CV_8UC4, batch.frame(batch.count()));
      cv::cvtColor(ahead_, rgba, ahead_.channels() == 1 ? cv::COLOR_GRAY2RGBA : cv::COLOR_BGR2RGBA);
      decodeAhead();
      // OpenCV 4.6 reports a frame's decode time when its presentation time is exactly 0
      // (cap_ffmpeg_impl.hpp: `pts != 0 ? pts : pkt_dts`), which with B-frames puts frame 0
      // at or after frame 1. Such a first frame is presented at 0.
      if (!container_times_ && handed_out_ == 0 && has_ahead_ && t >= ahead_t_) t = 0.0;
      if (handed_out_ > 0 && !(t > last_t_))
        throw io::InputError(path_.string(),
                             "frame " + std::to_string(handed_out_) + " at " + std::to_string(t) +
                                 " s does not follow the previous frame (" +
                                 std::to_string(last_t_) + " s): no usable timestamps");
      batch.ts.push_back(t);
      last_t_ = t;
      ++handed_out_;
    }
    if (!has_ahead_ && exact_count_ && handed_out_ < declared_)
      throw io::InputError(path_.string(), "truncated or corrupt: decoded " +
                                               std::to_string(handed_out_) + " of the " +
                                               std::to_string(declared_) + " frames it declares");
    return batch;
  }

 private:
  void decodeAhead() {
    has_ahead_ = false;
    bool grabbed = false;
    for (int failed = 0; failed < kMaxFailedGrabs && !grabbed; ++failed) grabbed = capture_->grab();
    if (!grabbed) return;
    if (!capture_->retrieve(ahead_) || ahead_.empty() || ahead_.cols != width_ ||
        ahead_.rows != height_ || ahead_.depth() != CV_8U)
      throw io::InputError(path_.string(), "frame " + std::to_string(decoded_) +
                                               " cannot be decoded to " + std::to_string(width_) +
                                               " x " + std::to_string(height_) + " 8-bit");
    ahead_t_ = capture_->get(cv::CAP_PROP_POS_MSEC) / 1000.0;
    if (!std::isfinite(ahead_t_))
      throw io::InputError(path_.string(),
                           "frame " + std::to_string(decoded_) + " has no timestamp");
    ++decoded_;
    has_ahead_ = true;
  }

  std::filesystem::path path_;
  std::optional<std::vector<double>> container_times_;
  std::unique_ptr<detail::VideoCapture> capture_;
  int width_ = 0, height_ = 0;
  std::size_t declared_ = 0, decoded_ = 0, handed_out_ = 0;
  cv::Mat ahead_;
  double ahead_t_ = 0.0, last_t_ = 0.0;
  bool has_ahead_ = false;
  bool exact_count_ = false;
};

}  // namespace

std::unique_ptr<FrameReader> openVideo(const std::filesystem::path& path) {
  return std::make_unique<VideoReader>(path);
}

}  // namespace ukfpano::media
