#include "ukfpano/render/stitch.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "ukfpano/core/ensure.hpp"

namespace ukfpano::render {
namespace {

double coveredFraction(std::size_t covered, const PanoramaSpec& pano) {
  return double(covered) / (double(pano.width) * pano.height);
}

}  // namespace

StitchPlan planStitch(const FrameStack& frames, const CameraModel& camera,
                      const RotationLog& rotations, const StitchOptions& options) {
  StitchPlan plan;
  plan.matched = matchFrames(frames.ts, rotations, options.time_offset_s, options.max_gap_s);
  plan.job.pano = options.pano;
  plan.job.camera = camera;
  plan.job.blend = options.blend;
  plan.job.frames = &frames;
  plan.job.frame_index = plan.matched.frame_index;
  plan.job.R_world_cam = plan.matched.R_world_cam;
  if (options.photometric) setPhotometric(plan.job, *options.photometric);
  return plan;
}

void setPhotometric(CompositeJob& job, const PhotometricModel& model, std::size_t first_frame) {
  job.compensate = true;
  job.vignetting = model.vignetting;
  job.gain.clear();
  if (model.gains.empty()) return;
  job.gain.reserve(job.size());
  for (std::uint32_t k : job.frame_index) job.gain.push_back(model.gain(first_frame + k));
}

bool fitsOneGo(const PanoramaSpec& pano) {
  return pano.width <= kMaxPanoramaSide && pano.height <= kMaxPanoramaSide / 2;
}

Rgba8Image stitch(Renderer& renderer, const CompositeJob& job, RenderStats* stats) {
  UKFPANO_ENSURE(fitsOneGo(job.pano));
  return renderer.render(job, job.fullRegion(), stats);
}

double stitchInto(Renderer& renderer, const CompositeJob& job, RowSink& sink,
                  const BandOptions& bands, RenderStats* stats, const BandProgress& progress) {
  const int W = job.pano.width, H = job.pano.height;
  if (!bands.force && fitsOneGo(job.pano)) {
    const Rgba8Image img = stitch(renderer, job, stats);
    sink.write(img);
    return coveredFraction(img.coveredPixels(), job.pano);
  }
  UKFPANO_ENSURE(bands.rows > 0 && bands.region_width > 0);
  const int rows = std::min(bands.rows, kMaxPanoramaSide / 2);
  const int region_w = std::min(bands.region_width, kMaxPanoramaSide);
  std::size_t covered = 0;
  const int band_count = (H + rows - 1) / rows;
  for (int b = 0; b < band_count; ++b) {
    const int y0 = b * rows, h = std::min(rows, H - y0);
    if (progress) progress(b, band_count, y0, h);
    Rgba8Image band(W, h);
    for (int x0 = 0; x0 < W; x0 += region_w) {
      const Region r{x0, y0, std::min(region_w, W - x0), h};
      const Rgba8Image part = renderer.render(job, r, stats);
      for (int y = 0; y < h; ++y)
        std::copy_n(part.at(0, y), std::size_t(r.width) * 4, band.at(x0, y));
    }
    covered += band.coveredPixels();
    sink.write(band);
  }
  return coveredFraction(covered, job.pano);
}

Rgba8Image stitch(Renderer& renderer, const FrameStack& frames, const CameraModel& camera,
                  const RotationLog& rotations, const StitchOptions& options, RenderStats* stats) {
  return stitch(renderer, planStitch(frames, camera, rotations, options).job, stats);
}

double stitchInto(Renderer& renderer, const FrameStack& frames, const CameraModel& camera,
                  const RotationLog& rotations, const StitchOptions& options, RowSink& sink,
                  const BandOptions& bands, RenderStats* stats, const BandProgress& progress) {
  return stitchInto(renderer, planStitch(frames, camera, rotations, options).job, sink, bands,
                    stats, progress);
}

double sphereCoverage(const Rgba8Image& equirect) {
  double covered = 0.0, total = 0.0;
  for (int row = 0; row < equirect.height; ++row) {
    const double elevation_rad = (0.5 - (row + 0.5) / equirect.height) * std::numbers::pi;
    int n = 0;
    for (int col = 0; col < equirect.width; ++col) n += equirect.at(col, row)[3] != 0;
    covered += n * std::cos(elevation_rad);
    total += equirect.width * std::cos(elevation_rad);
  }
  return total > 0.0 ? covered / total : 0.0;
}

}  // namespace ukfpano::render
