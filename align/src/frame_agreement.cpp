#include "ukfpano/align/frame_agreement.hpp"

#include <cmath>
#include <utility>
#include <vector>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"

namespace ukfpano::align {
namespace {

using Luma = std::vector<std::uint16_t>;

/// ITU-R BT.601 luma in 8.8 fixed point (77 + 150 + 29 = 256): the sum, exact in 16 bits.
std::uint16_t lumaSum(const std::uint8_t* rgba) {
  return std::uint16_t(77 * rgba[0] + 150 * rgba[1] + 29 * rgba[2]);
}
float luma(std::uint16_t sum) { return float(sum) / 256.0f; }

Luma lumaOf(const std::uint8_t* rgba, std::size_t pixels) {
  Luma out(pixels);
  for (std::size_t p = 0; p < pixels; ++p) out[p] = lumaSum(rgba + 4 * p);
  return out;
}

/// Bilinear luma at (u, v); contract: 0 <= u < w - 1, 0 <= v < h - 1.
float bilinearLuma(const Luma& f, int width, float u, float v) {
  const int x = int(u), y = int(v);
  const float fx = u - float(x), fy = v - float(y);
  const std::uint16_t* row0 = f.data() + std::size_t(y) * std::size_t(width) + std::size_t(x);
  const std::uint16_t* row1 = row0 + width;
  const float top = luma(row0[0]) * (1 - fx) + luma(row0[1]) * fx;
  const float bottom = luma(row1[0]) * (1 - fx) + luma(row1[1]) * fx;
  return top * (1 - fy) + bottom * fy;
}

FrameAgreementStream::PairSums pairSums(const render::CameraModel& camera,
                                        const std::vector<FrameAgreementStream::Sample>& grid,
                                        const Luma& a, const Luma& b, const glm::mat3& R_b_a) {
  FrameAgreementStream::PairSums s;
  s.grid = grid.size();
  for (const FrameAgreementStream::Sample& g : grid) {
    const auto uv = render::projectToCamera(camera, R_b_a * g.ray);
    if (!uv || !(uv->x >= 0.0f && uv->y >= 0.0f && uv->x < float(camera.width - 1) &&
                 uv->y < float(camera.height - 1)))
      continue;
    const double d =
        double(luma(a[std::size_t(g.y) * std::size_t(camera.width) + std::size_t(g.x)])) -
        double(bilinearLuma(b, camera.width, uv->x, uv->y));
    s.squared += d * d;
    s.absolute += std::abs(d);
    ++s.samples;
  }
  return s;
}

}  // namespace

FrameAgreementStream::FrameAgreementStream(const render::CameraModel& camera,
                                           std::vector<render::MatchedFrames> matched,
                                           const FrameAgreementOptions& options)
    : camera_(camera), matched_(std::move(matched)), options_(options) {
  UKFPANO_ENSURE(options.gap > 0 && options.stride_px > 0);
  for (const render::MatchedFrames& m : matched_) {
    UKFPANO_ENSURE(m.frame_index.size() == m.R_world_cam.size());
    // Entry of each stream frame in `m` (or none), so pairs are found by stream index.
    std::size_t size = 0;
    for (std::size_t k : m.frame_index) size = std::max(size, k + 1);
    std::vector<std::ptrdiff_t> entry(size, -1);
    for (std::size_t i = 0; i < m.frame_index.size(); ++i)
      entry[m.frame_index[i]] = std::ptrdiff_t(i);
    entry_.push_back(std::move(entry));
  }
  sums_.resize(matched_.size());
  for (int y = 0; y < camera.height; y += options.stride_px)
    for (int x = 0; x < camera.width; x += options.stride_px)
      grid_.push_back({x, y, render::cameraRay(camera, float(x), float(y))});
}

void FrameAgreementStream::add(const FrameStack& batch) {
  if (batch.count() == 0) return;
  UKFPANO_ENSURE(camera_.width == batch.width && camera_.height == batch.height);
  const std::size_t n = batch.count(), gap = options_.gap, first = seen_;
  const std::size_t pixels = std::size_t(batch.width) * std::size_t(batch.height);
  std::vector<Luma> fresh(n);
  parallelFor(n, options_.threads,
              [&](std::size_t k) { fresh[k] = lumaOf(batch.frame(k), pixels); });
  // Stream index m's luma: the window holds [first - window_.size(), first).
  const auto lumaAt = [&](std::size_t m) -> const Luma& {
    return m >= first ? fresh[m - first] : window_[window_.size() - (first - m)];
  };
  const auto entryOf = [&](std::size_t s, std::size_t m) {
    return m < entry_[s].size() ? entry_[s][m] : std::ptrdiff_t(-1);
  };
  struct Task {
    std::size_t s, a, b, fa, fb;  // set, entries in matched[s], stream indices
  };
  std::vector<Task> tasks;
  for (std::size_t m = std::max(first, gap); m < first + n; ++m)
    for (std::size_t s = 0; s < matched_.size(); ++s) {
      const std::ptrdiff_t a = entryOf(s, m - gap), b = entryOf(s, m);
      if (a >= 0 && b >= 0) tasks.push_back({s, std::size_t(a), std::size_t(b), m - gap, m});
    }
  std::vector<PairSums> sums(tasks.size());
  parallelFor(tasks.size(), options_.threads, [&](std::size_t t) {
    const Task& k = tasks[t];
    const render::MatchedFrames& m = matched_[k.s];
    // Frame a's camera ray -> world -> frame b's camera.
    const glm::mat3 R_b_a = glm::transpose(m.R_world_cam[k.b]) * m.R_world_cam[k.a];
    sums[t] = pairSums(camera_, grid_, lumaAt(k.fa), lumaAt(k.fb), R_b_a);
  });
  for (std::size_t t = 0; t < tasks.size(); ++t) sums_[tasks[t].s].push_back(sums[t]);
  for (Luma& l : fresh) {
    window_.push_back(std::move(l));
    if (window_.size() > gap) window_.pop_front();
  }
  seen_ += n;
}

std::optional<FrameAgreement> FrameAgreementStream::result(std::size_t which) const {
  UKFPANO_ENSURE(which < sums_.size());
  FrameAgreement out;
  double squared = 0, absolute = 0, overlap = 0;
  std::size_t samples = 0;
  for (const PairSums& s : sums_[which]) {
    if (s.samples == 0 || double(s.samples) < options_.min_overlap * double(s.grid)) continue;
    squared += s.squared;
    absolute += s.absolute;
    samples += s.samples;
    overlap += double(s.samples) / double(s.grid);
    ++out.pairs;
  }
  if (out.pairs == 0) return std::nullopt;
  const double mse = squared / double(samples);
  out.psnr_db = mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : INFINITY;
  out.mean_abs_diff = absolute / double(samples);
  out.mean_overlap = overlap / double(out.pairs);
  return out;
}

std::optional<FrameAgreement> frameAgreement(const FrameStack& frames,
                                             const render::CameraModel& camera,
                                             const render::MatchedFrames& matched,
                                             const FrameAgreementOptions& options) {
  UKFPANO_ENSURE(camera.width == frames.width && camera.height == frames.height);
  FrameAgreementStream stream(camera, {matched}, options);
  stream.add(frames);
  return stream.result(0);
}

}  // namespace ukfpano::align
