#include "ukfpano/bench/refine_bench.hpp"

#include <algorithm>
#include <random>
#include <thread>

#include "ukfpano/align/time_offset.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/faults.hpp"
#include "ukfpano/filter/interpolation.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/stitch.hpp"
#include "ukfpano/sim/synth.hpp"

namespace ukfpano::bench {
namespace {

using nlohmann::json;

constexpr double kFixtureOffsetS = 0.120;  ///< ../shared/data/README.md
constexpr double kTruthMaxGapS = 0.05;

std::filesystem::path need(const std::filesystem::path& p) {
  if (!std::filesystem::exists(p)) throw io::InputError(p, "missing (set UKFPANO_DATA)");
  return p;
}

/// The frame rotations of `log` turned into the truth's world frame by G^-1.
RotationLog inTruthWorld(RotationLog log, const Quat& q_estimate_truth) {
  for (Quat& q : log.q_world_body) q = q_estimate_truth.conjugate() * q;
  return log;
}

double psnrOf(render::Renderer& renderer, const RegistrationCase& c, const FrameStack& sharpened,
              const RotationLog& log, double offset_s, const Rgba8Image& world_small, int width,
              Rgba8Image& pano) {
  pano = render::stitch(
      renderer, sharpened, c.camera, log,
      {.pano = {width, width / 2}, .blend = render::Blend::kFeather, .time_offset_s = offset_s});
  return media::psnrWhereCovered(pano, world_small, pano);
}

/// The panoramas, and crops of kCropW x kCropH around the centroid of the covered pixels.
void writeImages(const std::filesystem::path& dir, const std::string& name,
                 const RegistrationScore& s) {
  constexpr int kCropW = 384, kCropH = 192;
  std::filesystem::create_directories(dir);
  const Rgba8Image& ref = s.pano_refined;
  double sx = 0, sy = 0, n = 0;
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x)
      if (ref.at(x, y)[3]) {
        sx += x;
        sy += y;
        ++n;
      }
  const int x0 = std::clamp(int(sx / std::max(n, 1.0)) - kCropW / 2, 0, ref.width - kCropW);
  const int y0 = std::clamp(int(sy / std::max(n, 1.0)) - kCropH / 2, 0, ref.height - kCropH);
  const std::pair<const char*, const Rgba8Image*> panos[] = {
      {"truth", &s.pano_truth}, {"ukf", &s.pano_prior}, {"refined", &s.pano_refined}};
  for (const auto& [label, pano] : panos) {
    media::writeImage(dir / (name + "_" + label + ".png"), *pano);
    media::writeImage(dir / (name + "_" + label + "_crop.png"),
                      media::crop(*pano, x0, y0, kCropW, kCropH));
  }
}

}  // namespace

RegistrationCase set8Case(const std::filesystem::path& data, std::optional<double> rate_hz) {
  RegistrationCase c;
  c.camera = render::defaultPinhole();
  c.world = media::readImage(need(data / "worlds/jordan_pond_4096x2048.jpg"));
  io::ViconLog vicon = io::loadVicon(need(data / "ese650/vicon/viconRot8.mat"));
  detectViconFaults(vicon.rotations, vicon.matrices);
  c.truth = std::move(vicon.rotations);
  const PreparedImu imu =
      prepareImu(io::loadEse650Imu(need(data / "ese650/imu/imuRaw8.mat")), Calibration::shipped());
  c.faults = imu.faults;
  c.prior = runFilter(imu, FilterParams{}, FilterMode::kUkf).asRotationLog();
  if (!rate_hz) {
    c.name = "fixture_1hz";
    c.frames = io::loadCameraFile(need(data / "synthetic/cam8_jordan_pond_1hz.mat"));
    c.truth_offset_s = kFixtureOffsetS;
    return c;
  }
  c.name = "synth_" + std::to_string(int(std::lround(*rate_hz))) + "hz";
  sim::SynthJob s;
  s.camera = c.camera;
  s.world = &c.world;
  s.supersample = 2;
  sim::addFramesAlong(s, c.truth, *rate_hz, 0.0);
  c.frames = sim::synthesizeCpu(s);
  return c;
}

void degradeFrames(FrameStack& frames, double noise_sigma, int blur_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_sigma);
  const int w = frames.width;
  std::vector<int> row(std::size_t(w) * 4);
  for (std::size_t k = 0; k < frames.count(); ++k)
    for (int y = 0; y < frames.height; ++y) {
      std::uint8_t* p = frames.frame(k) + std::size_t(y) * w * 4;
      for (int x = 0; x < w; ++x)
        for (int ch = 0; ch < 3; ++ch) {
          int s = 0, n = 0;
          for (int dx = -(blur_px / 2); dx < blur_px - blur_px / 2; ++dx) {
            const int xx = std::clamp(x + dx, 0, w - 1);
            s += p[xx * 4 + ch];
            ++n;
          }
          row[std::size_t(x) * 4 + ch] = int(std::lround(double(s) / n + noise(rng)));
        }
      for (int x = 0; x < w; ++x)
        for (int ch = 0; ch < 3; ++ch)
          p[x * 4 + ch] = std::uint8_t(std::clamp(row[std::size_t(x) * 4 + ch], 0, 255));
    }
}

RegistrationScore scoreRegistration(const RegistrationCase& c, const align::Registration& r,
                                    double prior_offset_s, render::Renderer* renderer,
                                    std::optional<int> pano_width, float sharpen) {
  std::vector<Quat> truth, prior, refined;
  for (std::size_t k = 0; k < r.frame_index.size(); ++k) {
    const auto q_truth = interpolateRotation(
        c.truth, c.frames.ts[r.frame_index[k]] - c.truth_offset_s, kTruthMaxGapS);
    const auto q_prior = interpolateRotation(c.prior, r.frame_times[k], 1.0);
    if (!q_truth || !q_prior) continue;
    truth.push_back(*q_truth);
    prior.push_back(*q_prior);
    refined.push_back(r.q_world_cam[k]);
  }
  RegistrationScore s;
  if (truth.empty()) return s;
  s.prior = gaugeFreeErrors(prior, truth);
  s.refined = gaugeFreeErrors(refined, truth);
  if (!renderer) return s;
  const int width = pano_width.value_or(render::nativePanoramaWidth(c.camera));
  const Rgba8Image world_small = media::resizeArea(c.world, width, width / 2);
  // As run and render stitch them: sharpened first (render/prefilter.hpp).
  FrameStack sharpened = c.frames;
  render::sharpenFrames(sharpened, sharpen);
  s.psnr_truth_db =
      psnrOf(*renderer, c, sharpened, c.truth, c.truth_offset_s, world_small, width, s.pano_truth);
  s.psnr_prior_db = psnrOf(*renderer, c, sharpened, inTruthWorld(c.prior, s.prior.q_estimate_truth),
                           prior_offset_s, world_small, width, s.pano_prior);
  s.psnr_refined_db =
      psnrOf(*renderer, c, sharpened, inTruthWorld(r.rotations, s.refined.q_estimate_truth),
             prior_offset_s, world_small, width, s.pano_refined);
  return s;
}

json refineBenchmark(const RefineBenchOptions& o, const std::function<void(const json&)>& row) {
  std::unique_ptr<render::Renderer> renderer;
  if (o.psnr) renderer = render::makeRenderer(o.renderer);
  json report = {{"benchmark", "refine"},
                 {"threads", o.threads ? o.threads : std::thread::hardware_concurrency()},
                 {"renderer", renderer ? renderer->description() : "none"},
                 {"results", json::array()}};
  std::vector<std::optional<double>> workloads;
  if (o.fixture) workloads.emplace_back();
  for (double r : o.rates_hz) workloads.emplace_back(r);
  for (const auto& rate : workloads) {
    const RegistrationCase c = set8Case(o.data, rate);
    const Stopwatch total;
    const Stopwatch offset_time;
    const auto offset =
        align::estimateTimeOffset(c.frames, c.camera, c.prior, {.threads = o.threads});
    if (!offset) throw std::runtime_error(c.name + ": time offset: " + offset.reason());
    const double offset_s = offset_time.seconds();
    align::RegistrationOptions ro;
    ro.threads = o.threads;
    const Stopwatch refine_time;
    const auto reg =
        align::refineRotations(c.frames, c.camera, c.prior, offset->offset_s, c.faults, ro);
    if (!reg) throw std::runtime_error(c.name + ": " + reg.reason());
    const double refine_s = refine_time.seconds();
    const double total_s = total.seconds();
    const RegistrationScore s =
        scoreRegistration(c, *reg, offset->offset_s, renderer.get(), o.width, o.sharpen);
    const align::RegistrationReport& rep = reg->report;
    json j = {{"name", c.name},
              {"frames", c.frames.count()},
              {"frames_registered", rep.frames_linked},
              {"pairs_tried", rep.pairs_tried},
              {"pairs_verified", rep.pairs_verified},
              {"matches_used", rep.matches_used},
              {"residual_rms_px",
               {{"before", rep.residual_rms_px_before}, {"after", rep.residual_rms_px_after}}},
              {"time_offset_s", offset->offset_s},
              {"stages_s",
               {{"time_offset", offset_s},
                {"pairs", rep.stages.pairs_s},
                {"detect", rep.stages.detect_s},
                {"match", rep.stages.match_s},
                {"verify", rep.stages.verify_s},
                {"solve", rep.stages.solve_s}}},
              {"refine_s", refine_s},
              {"total_s", total_s},
              {"error_deg",
               {{"prior_mean", s.prior.mean_deg},
                {"prior_max", s.prior.max_deg},
                {"mean", s.refined.mean_deg},
                {"max", s.refined.max_deg}}}};
    if (s.psnr_refined_db) {
      j["psnr_db"] = {{"truth", *s.psnr_truth_db},
                      {"prior", *s.psnr_prior_db},
                      {"refined", *s.psnr_refined_db},
                      {"width", s.pano_truth.width},
                      {"height", s.pano_truth.height}};
      if (!o.images_dir.empty()) writeImages(o.images_dir, c.name, s);
    }
    if (row) row(j);
    report["results"].push_back(std::move(j));
  }
  return report;
}

}  // namespace ukfpano::bench
