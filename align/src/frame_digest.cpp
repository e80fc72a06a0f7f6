#include "ukfpano/align/frame_digest.hpp"

#include <limits>
#include <utility>

#include "features.hpp"
#include "grey_levels.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"

namespace ukfpano::align {
namespace {

RegistrationOptions detectorOptions(const FeatureSettings& s) {
  RegistrationOptions o;
  o.features = s.kind;
  o.max_features = s.max_features;
  o.fast_threshold = s.fast_threshold;
  o.low_texture_fast_threshold = s.low_texture_fast_threshold;
  return o;
}

std::size_t floatBytes(const std::vector<std::vector<float>>& v) {
  std::size_t b = v.capacity() * sizeof(std::vector<float>);
  for (const auto& x : v) b += x.capacity() * sizeof(float);
  return b;
}

/// FrameDigest::photometric_grid of one RGBA frame.
std::vector<float> photometricGrid(const std::uint8_t* rgba, int width, int height) {
  constexpr int B = FrameDigest::kPhotometricBlock;
  // A clipped channel records less than the scene: a ratio with it would bias the gains. The
  // other channels of the block are still usable.
  constexpr std::uint8_t kLowClip = 2, kHighClip = 253;
  const int gw = width / B, gh = height / B;
  std::vector<float> grid(std::size_t(gw) * std::size_t(gh) * 3);
  for (int by = 0; by < gh; ++by)
    for (int bx = 0; bx < gw; ++bx) {
      std::uint32_t sum[3] = {0, 0, 0};
      bool clipped[3] = {false, false, false};
      for (int y = by * B; y < (by + 1) * B; ++y) {
        const std::uint8_t* p =
            rgba + (std::size_t(y) * std::size_t(width) + std::size_t(bx * B)) * 4;
        for (int x = 0; x < B; ++x, p += 4)
          for (int c = 0; c < 3; ++c) {
            sum[c] += p[c];
            clipped[c] = clipped[c] || p[c] <= kLowClip || p[c] >= kHighClip;
          }
      }
      float* g = grid.data() + (std::size_t(by) * std::size_t(gw) + std::size_t(bx)) * 3;
      for (int c = 0; c < 3; ++c)
        g[c] = clipped[c] ? std::numeric_limits<float>::quiet_NaN() : float(sum[c]) / float(B * B);
    }
  return grid;
}

}  // namespace

FeatureSettings featureSettings(const RegistrationOptions& o) {
  return {o.features, o.max_features, o.fast_threshold, o.low_texture_fast_threshold};
}

const std::vector<std::shared_ptr<const detail::DetectedFeatures>>* FrameDigest::featuresFor(
    const FeatureSettings& s) const {
  for (std::size_t k = 0; k < feature_settings.size(); ++k)
    if (feature_settings[k] == s) return &features[k];
  return nullptr;
}

void FrameDigest::releaseLevels() {
  grey_coarse = {};
  grey_fine = {};
}

std::size_t FrameDigest::bytes() const {
  std::size_t b = ts.capacity() * sizeof(double) + floatBytes(grey_coarse) + floatBytes(grey_fine) +
                  floatBytes(photometric_grid);
  for (const auto& set : features)
    for (const auto& f : set) b += sizeof(*f) + f->bytes();
  return b;
}

FrameDigest FrameDigest::subset(const std::vector<std::size_t>& keep) const {
  FrameDigest out;
  out.width = width;
  out.height = height;
  out.feature_settings = feature_settings;
  out.features.resize(features.size());
  for (std::size_t k : keep) {
    UKFPANO_ENSURE(k < count());
    out.ts.push_back(ts[k]);
    if (!grey_fine.empty()) {
      out.grey_coarse.push_back(grey_coarse[k]);
      out.grey_fine.push_back(grey_fine[k]);
    }
    if (!photometric_grid.empty()) out.photometric_grid.push_back(photometric_grid[k]);
    for (std::size_t s = 0; s < features.size(); ++s) out.features[s].push_back(features[s][k]);
  }
  return out;
}

DigestBuilder::DigestBuilder(DigestOptions options) : options_(std::move(options)) {
  digest_.feature_settings = options_.features;
  digest_.features.resize(options_.features.size());
}

void DigestBuilder::add(const FrameStack& batch) {
  if (batch.count() == 0) return;
  if (digest_.count() == 0) {
    digest_.width = batch.width;
    digest_.height = batch.height;
  }
  UKFPANO_ENSURE(batch.width == digest_.width && batch.height == digest_.height);
  const std::size_t first = digest_.count(), n = batch.count();
  digest_.ts.insert(digest_.ts.end(), batch.ts.begin(), batch.ts.end());
  if (options_.time_offset_levels) {
    digest_.grey_coarse.resize(first + n);
    digest_.grey_fine.resize(first + n);
  }
  for (auto& set : digest_.features) set.resize(first + n);
  if (options_.photometric_grid) digest_.photometric_grid.resize(first + n);
  std::vector<RegistrationOptions> detect;
  for (const FeatureSettings& s : options_.features) detect.push_back(detectorOptions(s));
  parallelFor(n, options_.threads, [&](std::size_t k) {
    const std::uint8_t* rgba = batch.frame(k);
    if (options_.time_offset_levels) {
      digest_.grey_coarse[first + k] =
          detail::greyLevel(rgba, batch.width, batch.height, FrameDigest::kCoarseFactor);
      digest_.grey_fine[first + k] =
          detail::greyLevel(rgba, batch.width, batch.height, FrameDigest::kFineFactor);
    }
    if (options_.photometric_grid)
      digest_.photometric_grid[first + k] = photometricGrid(rgba, batch.width, batch.height);
    for (std::size_t s = 0; s < detect.size(); ++s)
      digest_.features[s][first + k] = std::make_shared<const detail::DetectedFeatures>(
          detail::detectRaw(rgba, batch.width, batch.height, detect[s]));
  });
}

FrameDigest DigestBuilder::finish() && { return std::move(digest_); }

FrameDigest digestBatches(const std::function<FrameStack()>& next, const DigestOptions& options,
                          const std::function<void(std::size_t)>& after_batch) {
  DigestBuilder builder(options);
  for (;;) {
    const FrameStack batch = next();
    if (batch.count() == 0) break;
    builder.add(batch);
    if (after_batch) after_batch(builder.count());
  }
  return std::move(builder).finish();
}

FrameDigest digestFrames(const FrameStack& frames, const DigestOptions& options) {
  DigestBuilder builder(options);
  builder.add(frames);
  FrameDigest d = std::move(builder).finish();
  // An empty stack still has a size (a stage's size checks compare it with the camera's).
  d.width = frames.width;
  d.height = frames.height;
  return d;
}

}  // namespace ukfpano::align
