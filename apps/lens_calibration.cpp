#include "lens_calibration.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace ukfpano::app {
namespace {

/// The starting focal length without intrinsics, in frame widths.
constexpr float kStartFocalOfWidth = 0.5f;

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

}  // namespace

render::CameraModel calibrationStart(const CameraOptions& camera, int width, int height,
                                     const std::string& source, align::LensFamily family) {
  float f = kStartFocalOfWidth * float(width);
  float cx = (width - 1) * 0.5f, cy = (height - 1) * 0.5f;
  if (camera.givesIntrinsics()) {
    const render::CameraModel given = camera.model(width, height, source);
    f = given.fx;
    cx = given.cx;
    cy = given.cy;
  }
  // Of the family, with no distortion: the stages before registration (the IMU-to-camera
  // rotation, the time offset) measure image motion through it, and a pinhole start reads a
  // fisheye's pan so badly that no image rotation fits within their 1 px.
  return render::makeLens(family == align::LensFamily::kFisheye ? render::CameraKind::kFisheye
                                                                : render::CameraKind::kRadTan,
                          width, height, f, f, cx, cy, {});
}

void addLensCalibrationOptions(CLI::App& c, std::string& calibrate_lens, std::string& lens_out,
                               bool lens_out_needs_calibrate) {
  CLI::Option* calibrate =
      c.add_option("--calibrate-lens", calibrate_lens,
                   "self-calibrate the focal length and k1 of a fisheye or radtan (pinhole with "
                   "radial distortion) lens with the rotations; --fx/--cx/--cy then only start "
                   "it (default: half the frame width, the centre)")
          ->check(CLI::IsMember({"fisheye", "radtan"}));
  CLI::Option* out =
      c.add_option("--lens-out", lens_out,
                   "write the self-calibrated lens as an OpenCV calibration file (.yml, .yaml, "
                   ".json, .xml) for --lens")
          ->check([](const std::string& path) {
            const std::string ext = lowerExtension(path);
            if (ext == ".yml" || ext == ".yaml" || ext == ".json" || ext == ".xml")
              return std::string();
            return "a lens file is .yml, .yaml, .json or .xml: " + path;
          });
  if (lens_out_needs_calibrate) out->needs(calibrate);
}

std::optional<align::LensFamily> lensToCalibrate(const std::string& calibrate_lens,
                                                 const CameraOptions& camera, int width,
                                                 int height) {
  if (!calibrate_lens.empty()) return align::parseLensFamily(calibrate_lens);
  if (!camera.lacksModelFor(width, height)) return std::nullopt;
  return align::LensFamily::kFisheye;
}

void printLens(std::FILE* out, const align::RegistrationReport& report) {
  if (!report.lens) return;
  const align::LensEstimate& e = *report.lens;
  std::fprintf(out,
               "refine: lens %s %d x %d: f %.2f +- %.2f px, k1 %.5f +- %.5f (principal point "
               "%.1f, %.1f held; %.1f px from the prior alone, %d rounds, the optical axis "
               "turns %.1f deg over the %zu frames calibrated on, %.2f-%.2f s)\n",
               align::toString(e.family), e.width, e.height, e.focal_px, e.focal_sigma_px, e.k1,
               e.k1_sigma, e.cx, e.cy, e.coarse_focal_px, e.rounds, e.turn_deg, e.frames, e.t_start,
               e.t_end);
}

}  // namespace ukfpano::app
