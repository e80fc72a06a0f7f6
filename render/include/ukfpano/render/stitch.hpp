#pragma once
/// Frames + a rotation log + the camera clock offset -> a panorama, on either renderer: the one
/// path `ukfpano run`, `render` and `demo` take. Whole panoramas come back as an image;
/// panoramas larger than one region (or any, on request) are rendered band by band into a
/// RowSink, so memory stays bounded by one band (media::PanoramaFile writes a file that way).
#include <functional>
#include <optional>

#include "ukfpano/core/image.hpp"
#include "ukfpano/filter/imu_types.hpp"
#include "ukfpano/render/composite.hpp"
#include "ukfpano/render/frame_rotations.hpp"
#include "ukfpano/render/renderer.hpp"

namespace ukfpano::render {

struct StitchOptions {
  PanoramaSpec pano = {};
  Blend blend = Blend::kFeather;
  /// Camera clock offset: the frame stamped ts was captured at ts - time_offset_s on the
  /// rotation log's clock (the camera file convention ts = t_capture + offset).
  double time_offset_s = 0.0;
  double max_gap_s = 0.1;  ///< rotation-log gaps longer than this are not bridged
  /// Exposure compensation: the model's gains indexed by the frames' order in the input (the
  /// stack's, or the streamed read order); none: no compensation (CompositeJob::compensate).
  std::optional<PhotometricModel> photometric = std::nullopt;
};

/// Fills job's compensation from `model` for the job's entries, whose frame_index plus
/// `first_frame` is their index in the recording.
void setPhotometric(CompositeJob& job, const PhotometricModel& model, std::size_t first_frame = 0);

/// The job, and what became of each frame (used, outside the log, in a gap).
struct StitchPlan {
  CompositeJob job;
  MatchedFrames matched;
};

/// Every frame that has a rotation at ts - time_offset_s, oldest first. `frames` must outlive
/// the plan (the job points at it).
StitchPlan planStitch(const FrameStack& frames, const CameraModel& camera,
                      const RotationLog& rotations, const StitchOptions& options);

/// True when the panorama renders in one go: at most kMaxPanoramaSide x kMaxPanoramaSide / 2.
bool fitsOneGo(const PanoramaSpec& pano);

/// The whole panorama; contract: fitsOneGo(job.pano).
Rgba8Image stitch(Renderer& renderer, const CompositeJob& job, RenderStats* stats = nullptr);

/// Receives a panorama top to bottom: whole, or in bands of consecutive full-width rows.
class RowSink {
 public:
  virtual ~RowSink() = default;
  virtual void write(const Rgba8Image& rows) = 0;
};

struct BandOptions {
  int rows = 2048;                      ///< rows per band
  int region_width = kMaxPanoramaSide;  ///< widest region rendered at once
  bool force = false;                   ///< bands even when the panorama fits in one go
};

/// Called before each band: its index, the band count, its first row and its height.
using BandProgress = std::function<void(int band, int bands, int y0, int height)>;

/// The panorama into `sink`: in one piece when it fits one region and !bands.force, else band
/// by band, each band in regions at most bands.region_width wide. Returns the covered fraction.
double stitchInto(Renderer& renderer, const CompositeJob& job, RowSink& sink,
                  const BandOptions& bands, RenderStats* stats = nullptr,
                  const BandProgress& progress = {});

/// The one call from frames + rotation log + clock offset to a panorama: planStitch, then
/// stitch / stitchInto above. Callers that report which frames were used plan themselves.
Rgba8Image stitch(Renderer& renderer, const FrameStack& frames, const CameraModel& camera,
                  const RotationLog& rotations, const StitchOptions& options,
                  RenderStats* stats = nullptr);
double stitchInto(Renderer& renderer, const FrameStack& frames, const CameraModel& camera,
                  const RotationLog& rotations, const StitchOptions& options, RowSink& sink,
                  const BandOptions& bands = {}, RenderStats* stats = nullptr,
                  const BandProgress& progress = {});

/// Fraction of the sphere's solid angle that an equirectangular panorama covers (alpha > 0):
/// each row weighs cos(elevation), so the stretched rows near the poles count for what they
/// cover. In [0, 1]; 1 for a full sphere.
double sphereCoverage(const Rgba8Image& equirect);

}  // namespace ukfpano::render
