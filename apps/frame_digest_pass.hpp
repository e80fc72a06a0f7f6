#pragma once
/// The commands' first pass over the camera input: the frames stream through in batches
/// (media::openFrames) into an align::FrameDigest, which is all the image-based stages read
/// (the clock offset, the IMU-to-camera rotation, registration); the panorama and the seam
/// check are later streamed passes (streamed_render.hpp, refinement.hpp). So no command but
/// `render --gather` and `--video` holds the recording's pixels.
#include <memory>
#include <optional>
#include <string>

#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/media/frame_source.hpp"

namespace ukfpano::app {

/// What the stages of a command will read from the digest.
struct DigestNeeds {
  bool time_offset = false;  ///< --time-offset auto: the grey levels
  bool imu_to_cam = false;   ///< --imu-to-cam auto with an IMU: the default detector's features
  /// Registration's detector settings (featureSettings of its options), when it runs.
  std::optional<align::FeatureSettings> registration = {};
  bool photometric = false;  ///< --exposure auto: the photometric grids
  unsigned threads = 0;      ///< 0: one per core
};

align::DigestOptions digestOptions(const DigestNeeds& needs);

/// One pass over `cam` into a digest of what `needs` asks for, with "digest: N %" progress on
/// stderr for long reads. Throws io::InputError as media::openFrames and FrameReader::next do,
/// and when `cam` holds no frame.
align::FrameDigest digestCameraFrames(const std::string& cam, const DigestNeeds& needs);
/// The same from `reader`, `cam` already opened (its frame size gives the camera model first,
/// so a bad model is refused before the pass).
align::FrameDigest digestCameraFrames(std::unique_ptr<media::FrameReader> reader,
                                      const std::string& cam, const DigestNeeds& needs);

/// Hands the heap that the estimates freed (the digest, the registration's solve) back to the
/// system before a streamed pass: glibc keeps freed blocks in its arenas, so without this the
/// process's peak would be the estimates' heap plus the render's (karma: 760 MB instead of
/// the measured figure in docs/benchmarks.md).
void releaseFreedMemory();

}  // namespace ukfpano::app
