#include "video_render.hpp"

#include <cstdio>
#include <optional>

#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/media/panorama_file.hpp"
#include "ukfpano/media/video_file.hpp"
#include "ukfpano/render/panorama.hpp"
#include "ukfpano/render/prefilter.hpp"

namespace ukfpano::app {
namespace {

/// The growing panorama and its video: frames in, a video frame every `every` of them and one
/// after the last, the final image at finish().
class VideoSink {
 public:
  VideoSink(const render::Renderer& renderer, const render::PanoramaSpec& pano,
            const render::CameraModel& camera, render::Blend blend, const VideoOptions& video)
      : pano_spec_(pano), every_(std::size_t(video.every)) {
    if (!renderer.context())
      throw io::InputError(video.path, "--video needs the Vulkan renderer (not --cpu)");
    if (!render::fitsOneGo(pano))
      throw io::InputError(video.path, "--video renders at most 16384 x 8192");
    const int vw = std::min(video.max_width, pano.width) & ~1;  // encoders want even sizes
    const int vh = std::max(2, int(std::lround(double(vw) * pano.height / pano.width)) & ~1);
    path_ = video.path;
    size_ = {vw, vh};
    fps_ = video.fps;
    pano_.emplace(*renderer.context(), pano, camera, blend);
  }

  void add(const std::uint8_t* rgba, const glm::mat3& R_world_cam) {
    if (!file_) file_.emplace(path_, size_.first, size_.second, fps_);  // not before a frame
    const Stopwatch add;
    pano_->addFrame(rgba, R_world_cam);
    result_.add_frames_s += add.seconds();
    written_last_ = added_ % every_ == 0;
    if (written_last_) file_->write(pano_->snapshot());
    ++added_;
  }

  std::size_t added() const { return added_; }

  StreamResult finish(const std::filesystem::path& out) {
    const Rgba8Image final_image = pano_->snapshot();
    if (!written_last_) file_->write(final_image);
    media::writeImage(out, final_image, 92, media::panoramaXmp(pano_spec_));
    result_.video_frames = file_->framesWritten();
    file_->close();
    result_.covered =
        double(final_image.coveredPixels()) / (double(pano_spec_.width) * pano_spec_.height);
    return result_;
  }

 private:
  render::PanoramaSpec pano_spec_;
  std::size_t every_;
  std::string path_;
  std::pair<int, int> size_;
  double fps_ = 30;
  std::optional<render::Panorama> pano_;
  std::optional<media::VideoFile> file_;
  StreamResult result_;
  std::size_t added_ = 0;
  bool written_last_ = false;
};

/// "render: N %" once a second has passed, every 10 %.
class Percent {
 public:
  void operator()(std::size_t done, std::size_t total) {
    if (total == 0) return;
    const int percent = int(100 * done / total);
    if (percent < reported_ + 10 || started_.seconds() <= 1.0) return;
    std::fprintf(stderr, "render: %d %% (%zu of %zu frames)\n", percent, done, total);
    reported_ = percent;
  }

 private:
  Stopwatch started_;
  int reported_ = 0;
};

}  // namespace

StreamResult renderVideo(const render::Renderer& renderer, const render::CompositeJob& job,
                         const std::filesystem::path& out, const VideoOptions& video) {
  VideoSink sink(renderer, job.pano, job.camera, job.blend, video);
  Percent percent;
  for (std::size_t k = 0; k < job.size(); ++k) {
    sink.add(job.frames->frame(job.frame_index[k]), job.R_world_cam[k]);
    percent(k + 1, job.size());
  }
  StreamResult r = sink.finish(out);
  r.used = job.size();
  return r;
}

StreamResult renderVideo(const render::Renderer& renderer, const render::FrameBatches& next,
                         std::size_t declared, const render::CameraModel& camera,
                         const RotationLog& log, const render::StitchOptions& options,
                         float sharpen, const std::filesystem::path& out,
                         const VideoOptions& video) {
  VideoSink sink(renderer, options.pano, camera, options.blend, video);
  Percent percent;
  StreamResult counts;
  for (FrameStack batch = next(); batch.count() > 0; batch = next()) {
    counts.frames_read += batch.count();
    const render::StitchPlan plan = render::planStitch(batch, camera, log, options);
    counts.used += plan.matched.frame_index.size();
    counts.outside_range += plan.matched.outside_range;
    counts.in_gap += plan.matched.in_gap;
    render::sharpenFrames(batch, sharpen);
    for (std::size_t k = 0; k < plan.job.size(); ++k)
      sink.add(batch.frame(plan.job.frame_index[k]), plan.job.R_world_cam[k]);
    percent(counts.frames_read, declared);
  }
  if (counts.used == 0) return counts;
  StreamResult r = sink.finish(out);
  r.frames_read = counts.frames_read;
  r.used = counts.used;
  r.outside_range = counts.outside_range;
  r.in_gap = counts.in_gap;
  return r;
}

}  // namespace ukfpano::app
