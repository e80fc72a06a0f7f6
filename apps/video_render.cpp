#include "video_render.hpp"

#include <cstdio>

#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/media/panorama_file.hpp"
#include "ukfpano/media/video_file.hpp"
#include "ukfpano/render/panorama.hpp"
#include "ukfpano/render/stitch.hpp"

namespace ukfpano::app {

StreamResult renderVideo(const render::Renderer& renderer, const render::CompositeJob& job,
                         const std::filesystem::path& out, const VideoOptions& video) {
  if (!renderer.context())
    throw io::InputError(video.path, "--video needs the Vulkan renderer (not --cpu)");
  if (!render::fitsOneGo(job.pano))
    throw io::InputError(video.path, "--video renders at most 16384 x 8192");
  const int vw = std::min(video.max_width, job.pano.width) & ~1;  // encoders want even sizes
  const int vh = std::max(2, int(std::lround(double(vw) * job.pano.height / job.pano.width)) & ~1);
  media::VideoFile file(video.path, vw, vh, video.fps);
  render::Panorama pano(*renderer.context(), job.pano, job.camera, job.blend);
  StreamResult r;
  const Stopwatch started;
  int reported = 0;
  for (std::size_t k = 0; k < job.size(); ++k) {
    const Stopwatch add;
    pano.addFrame(job.frames->frame(job.frame_index[k]), job.R_world_cam[k]);
    r.add_frames_s += add.seconds();
    if (k % std::size_t(video.every) == 0 || k + 1 == job.size()) file.write(pano.snapshot());
    const int percent = int(100 * (k + 1) / job.size());
    if (percent >= reported + 10 && started.seconds() > 1.0) {
      std::fprintf(stderr, "render: %d %% (%zu of %zu frames)\n", percent, k + 1, job.size());
      reported = percent;
    }
  }
  const Rgba8Image final_image = pano.snapshot();
  media::writeImage(out, final_image, 92, media::panoramaXmp(job.pano));
  r.video_frames = file.framesWritten();
  file.close();
  r.covered = double(final_image.coveredPixels()) / (double(job.pano.width) * job.pano.height);
  return r;
}

}  // namespace ukfpano::app
