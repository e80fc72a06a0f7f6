#pragma once
/// What the render, synth, align, run, bench render and demo commands share: rotation sources,
/// camera models, the renderer choice and progress lines.
#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <string>

#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/filter/imu_types.hpp"
#include "ukfpano/media/panorama_file.hpp"
#include "ukfpano/render/geometry.hpp"
#include "ukfpano/render/renderer.hpp"
#include "ukfpano/render/stitch.hpp"

namespace ukfpano::align {
struct FrameDigest;  // ukfpano/align/frame_digest.hpp
}

namespace ukfpano::app {

/// Exactly one of --rotations (estimate CSV), --vicon (viconRotN.mat, faults marked invalid),
/// --imu (raw IMU, filtered here with the shipped calibration and parameters); CLI11 refuses
/// none or several when parsing. --imu-to-cam (with --imu only) turns the IMU into the camera
/// frame before filtering (imu_orientation.hpp).
struct RotationSource {
  std::string rotations, vicon, imu;
  std::string imu_to_cam = "auto";
  std::string smooth = "on";  ///< --smooth, with --imu
  void addOptions(CLI::App& c);
  /// The log; with --imu, the IMU's fault intervals go to `imu_faults` when given (the
  /// registration drops its gyro priors across them), and `frames` (their digest) with
  /// `camera`, when given,
  /// let --imu-to-cam auto estimate the rotation (without them the IMU's axes are taken).
  /// `gyro_offset_s` receives the clock offset the IMU-to-camera estimate found, if it ran.
  RotationLog load(std::vector<FaultInterval>* imu_faults = nullptr,
                   const align::FrameDigest* frames = nullptr,
                   const render::CameraModel* camera = nullptr,
                   std::optional<double>* gyro_offset_s = nullptr) const;
};

/// --camera and optional intrinsics, or --lens (an OpenCV calibration file, which excludes
/// the others); defaults are the models of docs/conventions.md for 320 x 240.
struct CameraOptions {
  std::string kind = "pinhole";
  std::optional<float> fx, fy, cx, cy;
  std::string lens;
  void addOptions(CLI::App& c);
  /// The model for frames of width x height. InputError naming `source` when the frames are
  /// not 320 x 240 and no intrinsics were given or the intrinsics do not fit the frames
  /// (render::cameraModelProblem); naming the lens file when it is unreadable, absurd or for
  /// frames of another size.
  render::CameraModel model(int width, int height, const std::string& source) const;
  /// True when --fx, --fy, --cx or --cy is given.
  bool givesIntrinsics() const { return fx || fy || cx || cy; }
  /// True when model() has nothing to build a model of width x height from: no lens file, no
  /// intrinsics, and frames of another size than the default model's (320 x 240).
  bool lacksModelFor(int width, int height) const;
  /// For synth, which makes the frames: the lens file's own frame size, else model(320, 240).
  render::CameraModel synthModel(const std::string& source) const;
};

/// "LABEL: N %" on stderr once the work has run for a second, then every 10 %.
class ProgressLine {
 public:
  explicit ProgressLine(const char* label = "render") : label_(label) {}
  void restart();
  /// No more percentages until the next restart (banded renders report per band instead).
  void mute() { reported_percent_ = 100; }
  void operator()(std::size_t done, std::size_t total);

 private:
  const char* label_;
  Stopwatch elapsed_;
  int reported_percent_ = 0;
};

/// --cpu, --device, --validation, --upload.
struct BackendOptions {
  bool cpu = false;
  std::optional<int> device;
  bool validation = false;
  std::string upload = "auto";
  /// Not an option: frame memory per GPU dispatch (streamed renders bound it lower).
  std::uint64_t frame_budget_bytes = 512ull << 20;
  void addOptions(CLI::App& c);
};

/// The renderer the options ask for, its name printed on stderr; GPU progress goes to
/// `progress` when given.
/// --blend of render and run: the option with its choices and help.
void addBlendOption(CLI::App& c, std::string& blend);
/// Why --blend `blend` cannot render this panorama (one line, no period), or nullopt.
/// Multi-band collapses whole levels, so it renders in one go only: not band by band
/// (--banded, or beyond 16384 x 8192) and not into a growing --video.
std::optional<std::string> blendProblem(const std::string& blend, const render::PanoramaSpec& pano,
                                        bool banded, bool video);

std::unique_ptr<render::Renderer> openRenderer(const BackendOptions& o,
                                               ProgressLine* progress = nullptr);

/// render::stitchInto the file, then commit: whole or band by band ("render: band i/n" on
/// stderr), GPU progress on `progress` for whole renders. Returns the covered fraction.
double stitchToFile(render::Renderer& renderer, const render::CompositeJob& job,
                    media::PanoramaFile& file, const render::BandOptions& bands,
                    ProgressLine& progress, render::RenderStats* stats = nullptr);

}  // namespace ukfpano::app
