#include "frame_digest_pass.hpp"

#include <cstdio>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <memory>

#include "render_setup.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/media/frame_source.hpp"

namespace ukfpano::app {

void releaseFreedMemory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

align::DigestOptions digestOptions(const DigestNeeds& needs) {
  align::DigestOptions o;
  o.time_offset_levels = needs.time_offset;
  o.photometric_grid = needs.photometric;
  o.threads = needs.threads;
  o.features.clear();
  if (needs.imu_to_cam) o.features.push_back(align::FeatureSettings{});
  if (needs.registration && !(needs.imu_to_cam && *needs.registration == align::FeatureSettings{}))
    o.features.push_back(*needs.registration);
  return o;
}

align::FrameDigest digestCameraFrames(const std::string& cam, const DigestNeeds& needs) {
  return digestCameraFrames(media::openFrames(cam), cam, needs);
}

align::FrameDigest digestCameraFrames(std::unique_ptr<media::FrameReader> reader,
                                      const std::string& cam, const DigestNeeds& needs) {
  const std::size_t declared = reader->declaredCount();
  const std::size_t batch_frames = media::streamBatchFrames(reader->width(), reader->height());
  ProgressLine progress("digest");
  align::FrameDigest digest =
      align::digestBatches([&] { return reader->next(batch_frames); }, digestOptions(needs),
                           [&](std::size_t read) { progress(read, declared); });
  if (digest.count() == 0) throw io::InputError(cam, "holds no frame");
  const double pixels = double(digest.count()) * digest.width * digest.height * 4;
  std::fprintf(stderr, "digest: %zu frames of %d x %d: %.1f MiB (%.0f %% of their RGBA)\n",
               digest.count(), digest.width, digest.height, double(digest.bytes()) / 1048576.0,
               100.0 * double(digest.bytes()) / pixels);
  return digest;
}

}  // namespace ukfpano::app
