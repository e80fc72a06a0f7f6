#include "ukfpano/align/frame_digest.hpp"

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
  std::size_t b = ts.capacity() * sizeof(double) + floatBytes(grey_coarse) + floatBytes(grey_fine);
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
