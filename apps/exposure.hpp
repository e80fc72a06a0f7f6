#pragma once
/// `--exposure auto|rgb|off` of `render` and `run`: the photometric model (exposure gains, lens
/// vignetting; render/photometric.hpp) estimated from the frames' digest and the rotations
/// (align::estimatePhotometric; rgb: a gain per channel, for white balance), applied by the
/// render pass (docs/rendering.md#exposure-and-vignetting).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/align/photometric.hpp"
#include "ukfpano/filter/imu_types.hpp"
#include "ukfpano/render/photometric.hpp"

namespace ukfpano::app {

void addExposureOption(CLI::App& c, std::string& exposure);

/// Whether `--exposure` asks for an estimate (auto or rgb).
inline bool compensatesExposure(const std::string& exposure) { return exposure != "off"; }

/// Why `--video` renders are not compensated (the growing render::Panorama adds frames as
/// they are).
inline constexpr const char* kVideoUncompensated =
    "--video: the growing panorama is not compensated";

/// What the exposure stage found: the estimate, or why there is none (mode "off", or the
/// estimate's failure, after which the panorama is rendered without compensation).
struct ExposureResult {
  std::string mode = "off";
  std::optional<align::PhotometricEstimate> estimate;
  std::string failure;
  /// The model for StitchOptions::photometric: set only when estimated.
  std::optional<render::PhotometricModel> model() const {
    return estimate ? std::optional(estimate->model) : std::nullopt;
  }
};

/// The estimate of `mode` ("auto" or "rgb") over `digest` (which holds photometric grids) with
/// the frames' rotations from `log` at `time_offset_s`; prints its line (or the failure) on
/// stderr.
ExposureResult estimateExposure(const std::string& mode, const align::FrameDigest& digest,
                                const RotationLog& log, double time_offset_s,
                                const render::CameraModel& camera);

/// The report's "exposure" object: mode, vignetting (a, b, c and V at the farthest corner),
/// the gains per frame of the input (a number for grey gains, [r, g, b] otherwise), the
/// solve's figures; or the failure.
nlohmann::json exposureJson(const ExposureResult& e, const render::CameraModel& camera);

/// "exposure: ..." one line.
void printExposure(std::FILE* out, const ExposureResult& e, const render::CameraModel& camera);

}  // namespace ukfpano::app
