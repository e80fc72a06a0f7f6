#pragma once
/// What the image-based stages need from the frames, computed while they stream through in
/// batches (media::FrameReader), so that no stage holds the recording's pixels
/// (docs/alignment.md#the-frame-digest): per frame its time, the grey pyramid levels of the
/// time-offset search (1/4 and 1/2 of the frame size, float) and the detector's keypoints and
/// descriptors for each detector setting asked for. The frames' pixels are dropped batch by
/// batch; the seam check, which needs two full frames 10 apart, streams again
/// (FrameAgreementStream).
#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "ukfpano/align/registration.hpp"
#include "ukfpano/core/image.hpp"

namespace ukfpano::align {

namespace detail {
struct DetectedFeatures;  // features.hpp: OpenCV keypoints and descriptors
}

/// The detector settings of RegistrationOptions: two option sets with equal settings detect
/// the same features on a frame.
struct FeatureSettings {
  FeatureKind kind = FeatureKind::kOrb;
  int max_features = 2000;
  int fast_threshold = 5;
  int low_texture_fast_threshold = 1;
  bool operator==(const FeatureSettings&) const = default;
};
FeatureSettings featureSettings(const RegistrationOptions& o);

struct DigestOptions {
  /// The grey levels of estimateTimeOffset (31 % of the RGBA bytes: off when the offset is
  /// given).
  bool time_offset_levels = true;
  /// One feature set per setting: the default one serves measureImageRotations (and
  /// registration with default options), another registration's `--features`.
  std::vector<FeatureSettings> features = {FeatureSettings{}};
  /// The RGB grids of estimatePhotometric (exposure compensation).
  bool photometric_grid = false;
  unsigned threads = 0;  ///< 0: one per core
};

struct FrameDigest {
  int width = 0, height = 0;
  std::vector<double> ts;  ///< capture stamps as stored, one per frame (the stack's order)
  /// estimateTimeOffset's grey levels, frame size / kCoarseFactor and / kFineFactor (row-major
  /// luma 0..255, each the mean of its block); empty without DigestOptions::time_offset_levels.
  static constexpr int kCoarseFactor = 4, kFineFactor = 2;
  std::vector<std::vector<float>> grey_coarse, grey_fine;
  /// estimatePhotometric's grids: frame k's RGB means over kPhotometricBlock-pixel blocks,
  /// photometricGridWidth() x photometricGridHeight(), row-major, 3 floats a block (0..255),
  /// NaN in a channel where the block holds a clipped value of it (<= 2 or >= 253); empty without
  /// DigestOptions::photometric_grid. 3.6 k floats for 320 x 240.
  static constexpr int kPhotometricBlock = 8;
  std::vector<std::vector<float>> photometric_grid;
  int photometricGridWidth() const { return width / kPhotometricBlock; }
  int photometricGridHeight() const { return height / kPhotometricBlock; }
  std::vector<FeatureSettings> feature_settings;
  /// features[s][k]: frame k's features of feature_settings[s] (shared: a subset of the frames
  /// copies no features).
  std::vector<std::vector<std::shared_ptr<const detail::DetectedFeatures>>> features;

  std::size_t count() const { return ts.size(); }
  bool hasLevels() const { return !grey_fine.empty() || ts.empty(); }
  /// The feature set of `s`, or nullptr when the digest has none.
  const std::vector<std::shared_ptr<const detail::DetectedFeatures>>* featuresFor(
      const FeatureSettings& s) const;
  /// Drops the grey levels (once the time offset is known).
  void releaseLevels();
  /// Heap bytes held: the memory figure of docs/alignment.md.
  std::size_t bytes() const;
  /// The frames `keep` (indices, in this order) as a digest of their own.
  FrameDigest subset(const std::vector<std::size_t>& keep) const;
};

/// Builds a digest one batch at a time (each batch's frames in parallel); the batches' times
/// must increase as media::FrameReader delivers them.
class DigestBuilder {
 public:
  explicit DigestBuilder(DigestOptions options = {});
  /// Digests the frames of `batch` (all of one size, the first batch's).
  void add(const FrameStack& batch);
  std::size_t count() const { return digest_.count(); }
  FrameDigest finish() &&;

 private:
  DigestOptions options_;
  FrameDigest digest_;
};

/// Every batch `next` gives, until an empty one, through a DigestBuilder (a pass over
/// media::FrameReader::next); `after_batch` is called with the frames digested so far. Only one
/// batch of pixels is alive at a time.
FrameDigest digestBatches(const std::function<FrameStack()>& next, const DigestOptions& options,
                          const std::function<void(std::size_t)>& after_batch = {});

/// The digest of a whole stack (what the FrameStack entry points of the stages build).
FrameDigest digestFrames(const FrameStack& frames, const DigestOptions& options = {});

}  // namespace ukfpano::align
