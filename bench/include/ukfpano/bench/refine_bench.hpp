#pragma once
/// `ukfpano bench refine` and the registration tests' workloads: Vicon set 8 frames of the
/// Jordan Pond world (the shared 1 Hz fixture, or synthesised at a rate), the UKF prior from
/// imuRaw8 (shipped calibration and parameters), Vicon as the truth. Figures, never tests;
/// the tests assert on the same workloads.
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "ukfpano/align/registration.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/renderer.hpp"

namespace ukfpano::bench {

struct RegistrationCase {
  std::string name;
  FrameStack frames;
  render::CameraModel camera;
  RotationLog prior;                  ///< the UKF on the IMU clock
  std::vector<FaultInterval> faults;  ///< the IMU's (set 8: a stuck gyro channel)
  RotationLog truth;                  ///< Vicon, faults marked invalid
  double truth_offset_s = 0;          ///< the frame stamped ts was taken at truth time ts - this
  Rgba8Image world;                   ///< the world image the frames were made from
};

/// Set 8 from the dataset folder (UKFPANO_DATA): the fixture when rate_hz is empty, else frames
/// synthesised along Vicon at rate_hz (CPU, supersample 2, stamped on the Vicon clock).
/// Throws io::InputError when a file is missing.
RegistrationCase set8Case(const std::filesystem::path& data, std::optional<double> rate_hz);

/// Gaussian noise (sigma in levels, per channel) and a horizontal box blur of blur_px pixels
/// (motion blur), seeded.
void degradeFrames(FrameStack& frames, double noise_sigma, int blur_px, unsigned seed);

struct RegistrationScore {
  GaugeFreeErrors prior, refined;  ///< at the frame times, each after its own best rotation
  std::optional<double> psnr_truth_db, psnr_prior_db, psnr_refined_db;
  Rgba8Image pano_truth, pano_prior, pano_refined;  ///< with a renderer
};

/// Errors of the prior and of the refined rotations against the truth at the frames' capture
/// times; with a renderer, also the PSNR of feather panoramas (width x width / 2, by default the
/// frames' own resolution, render::nativePanoramaWidth) against the world after removing each
/// one's global rotation (with the truth rotations as the reference).
RegistrationScore scoreRegistration(const RegistrationCase& c, const align::Registration& r,
                                    double prior_offset_s, render::Renderer* renderer = nullptr,
                                    std::optional<int> width = {},
                                    float sharpen = render::kDefaultSharpen);

struct RefineBenchOptions {
  std::filesystem::path data;             ///< dataset folder
  std::vector<double> rates_hz = {10.0};  ///< synthesised sets, after the fixture
  bool fixture = true;
  unsigned threads = 0;
  bool psnr = true;
  std::optional<int> width;                 ///< of the PSNR panoramas; default: native
  float sharpen = render::kDefaultSharpen;  ///< their interpolation prefilter
  /// When set: each workload's panoramas (truth, UKF, refined rotations) and a crop of each
  /// around the covered region's centre, as PNG files here.
  std::filesystem::path images_dir;
  render::RendererOptions renderer;
};

/// The report (benchmark, machine, results[]): per workload the stage times, pairs, frames
/// linked, errors and PSNR; `row` is called with each entry of results[] as it completes.
nlohmann::json refineBenchmark(const RefineBenchOptions& options,
                               const std::function<void(const nlohmann::json& row)>& row = {});

}  // namespace ukfpano::bench
