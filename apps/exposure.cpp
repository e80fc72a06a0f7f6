#include "exposure.hpp"

#include <algorithm>
#include <cmath>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/render/frame_rotations.hpp"

namespace ukfpano::app {
namespace {

/// V at the frame's farthest corner: the fall-off the estimate claims.
double cornerFactor(const render::Vignetting& v, const render::CameraModel& camera) {
  const double s = std::pow(render::maxVignettingRadius(camera), 2);
  return 1.0 + s * (v.a + s * (v.b + s * v.c));
}

}  // namespace

void addExposureOption(CLI::App& c, std::string& exposure) {
  c.add_option("--exposure", exposure,
               "exposure compensation: auto (default) estimates a gain per frame and the lens "
               "vignetting from the overlaps and divides them out; rgb estimates a gain per "
               "channel of each frame instead (white balance that changes from frame to "
               "frame); off renders the frames as they are")
      ->check(CLI::IsMember({"auto", "rgb", "off"}));
}

ExposureResult estimateExposure(const std::string& mode, const align::FrameDigest& digest,
                                const RotationLog& log, double time_offset_s,
                                const render::CameraModel& camera) {
  UKFPANO_ENSURE(mode == "auto" || mode == "rgb");
  ExposureResult r;
  r.mode = mode;
  const render::MatchedFrames frames = render::matchFrames(digest.ts, log, time_offset_s);
  align::PhotometricOptions options;
  options.per_channel = mode == "rgb";
  Result<align::PhotometricEstimate> e =
      align::estimatePhotometric(digest, frames, camera, options);
  if (e)
    r.estimate = std::move(e).value();
  else
    r.failure = e.reason();
  printExposure(stderr, r, camera);
  return r;
}

nlohmann::json exposureJson(const ExposureResult& e, const render::CameraModel& camera) {
  nlohmann::json j = {{"mode", e.mode}};
  if (!e.failure.empty()) j["failed"] = e.failure;
  if (!e.estimate) return j;
  const align::PhotometricEstimate& p = *e.estimate;
  const render::Vignetting& v = p.model.vignetting;
  j["vignetting"] = {{"a", v.a},
                     {"b", v.b},
                     {"c", v.c},
                     {"radius", "distance from the principal point / half-diagonal"},
                     {"at_corner", cornerFactor(v, camera)}};
  nlohmann::json gains = nlohmann::json::array();
  for (const glm::vec3& g : p.model.gains)
    if (g.r == g.g && g.g == g.b)
      gains.push_back(g.r);
    else
      gains.push_back({g.r, g.g, g.b});
  j["gains"] = std::move(gains);
  const align::PhotometricReport& r = p.report;
  j["frames"] = r.frames;
  j["frames_linked"] = r.linked;
  j["pairs"] = r.pairs;
  j["samples"] = r.samples;
  j["fall_off_pairs"] = r.fall_off_pairs;
  j["log_ratio_rms_before"] = r.rms_before;
  j["log_ratio_rms_after"] = r.rms_after;
  j["iterations"] = r.iterations;
  j["solve_s"] = r.solve_s;
  return j;
}

void printExposure(std::FILE* out, const ExposureResult& e, const render::CameraModel& camera) {
  if (!e.estimate) {
    if (e.failure == kVideoUncompensated)
      std::fprintf(out, "exposure: off (%s)\n", kVideoUncompensated);
    else if (e.failure.empty())
      std::fprintf(out, "exposure: off\n");
    else
      std::fprintf(out, "exposure: not estimated (%s); rendering without compensation\n",
                   e.failure.c_str());
    return;
  }
  const align::PhotometricEstimate& p = *e.estimate;
  glm::vec3 lo(1e9f), hi(0.0f);
  for (const glm::vec3& g : p.model.gains) {
    lo = glm::min(lo, g);
    hi = glm::max(hi, g);
  }
  char gains[96];
  if (e.mode == "rgb")
    std::snprintf(gains, sizeof gains, "r %.3f-%.3f, g %.3f-%.3f, b %.3f-%.3f", double(lo.r),
                  double(hi.r), double(lo.g), double(hi.g), double(lo.b), double(hi.b));
  else
    std::snprintf(gains, sizeof gains, "%.3f-%.3f", double(lo.r), double(hi.r));
  const render::Vignetting& v = p.model.vignetting;
  const align::PhotometricReport& r = p.report;
  char fall_off[48] = "";
  if (r.fall_off_pairs > 0)
    std::snprintf(fall_off, sizeof fall_off, " (the fall-off from %zu)", r.fall_off_pairs);
  std::fprintf(out,
               "exposure: gains %s over %zu frames (%zu linked), vignetting 1 %+.3f r^2 %+.3f r^4 "
               "%+.3f r^6 (%.3f at the corners); log-ratio RMS %.3f -> %.3f over %zu pairs%s, "
               "%.2f s\n",
               gains, r.frames, r.linked, double(v.a), double(v.b), double(v.c),
               cornerFactor(v, camera), r.rms_before, r.rms_after, r.pairs, fall_off, r.solve_s);
}

}  // namespace ukfpano::app
