#pragma once
/// Lens self-calibration for the commands (refine): the starting model, the lens file, the
/// lines that report the estimate.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <string>

#include "render_setup.hpp"
#include "ukfpano/align/registration.hpp"

namespace ukfpano::app {

/// The starting model of self-calibration for width x height frames: a lens of `family` with
/// no distortion, its focal length and principal point from the camera options when any
/// intrinsic is given (validated as for any model), else a focal length of half the width (the
/// coarse estimate searches a quarter to four times it) and the frame's centre.
render::CameraModel calibrationStart(const CameraOptions& camera, int width, int height,
                                     const std::string& source, align::LensFamily family);

/// --calibrate-lens fisheye|radtan and --lens-out FILE (.yml, .yaml, .json, .xml). With
/// `lens_out_needs_calibrate` (refine) --lens-out needs --calibrate-lens; run self-calibrates
/// whenever no lens is given, so there it needs only that (checked by the command).
void addLensCalibrationOptions(CLI::App& c, std::string& calibrate_lens, std::string& lens_out,
                               bool lens_out_needs_calibrate);

/// The lens family to self-calibrate: --calibrate-lens's, else a fisheye when the camera
/// options give no model for width x height frames, else none (the model is given).
std::optional<align::LensFamily> lensToCalibrate(const std::string& calibrate_lens,
                                                 const CameraOptions& camera, int width,
                                                 int height);

/// "refine: lens fisheye f 316.5 +- 0.04 px, k1 -0.0200 +- 0.00003 ..." (nothing without one).
void printLens(std::FILE* out, const align::RegistrationReport& report);

}  // namespace ukfpano::app
