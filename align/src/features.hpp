#pragma once
/// Feature detection (OpenCV features2d) and matching guided by the prior for registration.
#include <opencv2/core.hpp>
#include <optional>
#include <utility>
#include <vector>

#include "ukfpano/align/registration.hpp"

namespace ukfpano::align::detail {

struct FrameFeatures {
  std::vector<cv::Point2f> px;  ///< keypoint centres, pixels (col, row)
  /// Keypoint size over the smallest in the frame: ~ the pyramid scale it was found at, and
  /// so the scale of its localisation error.
  std::vector<float> scale;
  cv::Mat descriptors;  ///< one row per keypoint (float for SIFT)
  /// Binary descriptors as 64-bit words, `words` per keypoint, zero-padded (ORB, AKAZE).
  std::vector<std::uint64_t> bits;
  int words = 0;
  /// Keypoints are stored sorted by square cells of kCellPx (row-major over the frame); the
  /// keypoints of cell c are [cell_start[c], cell_start[c + 1]), so a window's rows of cells
  /// are contiguous runs of descriptors.
  std::vector<int> cell_start;
  int cell_cols = 0, cell_rows = 0;
  std::size_t size() const { return px.size(); }
};

/// What the detector found on one frame, in its order, before the keypoints are corrected
/// and sorted into cells (finishFeatures): what a FrameDigest keeps per frame.
struct DetectedFeatures {
  int width = 0, height = 0;  ///< of the frame
  /// What finishFeatures reads of the detector's cv::KeyPoints, one entry per keypoint (16
  /// bytes of its 28: angle, response and class id are not used after detection).
  std::vector<float> x, y, size;
  std::vector<int> octave;  ///< cv::KeyPoint::octave (SIFT packs more than the level in it)
  cv::Mat descriptors;      ///< one row per keypoint
  std::size_t count() const { return x.size(); }
  /// Heap bytes held (for the digest's memory figure).
  std::size_t bytes() const {
    return (x.capacity() + y.capacity() + size.capacity()) * sizeof(float) +
           octave.capacity() * sizeof(int) + descriptors.total() * descriptors.elemSize();
  }
};

/// The detector's pass(es) over one RGBA frame (grey by OpenCV's luma weights); only the
/// detector settings of `o` matter (FeatureSettings).
DetectedFeatures detectRaw(const std::uint8_t* rgba, int width, int height,
                           const RegistrationOptions& o);

/// The keypoints of `d` corrected for ORB's pyramid levels when o.calibrate is set, sorted
/// into cells, descriptors packed for matching.
FrameFeatures finishFeatures(const DetectedFeatures& d, const RegistrationOptions& o);

/// Keypoints and descriptors of one RGBA frame: finishFeatures(detectRaw(...)).
FrameFeatures detectFeatures(const std::uint8_t* rgba, int width, int height,
                             const RegistrationOptions& o);

/// (index in a, index in b) of the matches that pass Lowe's ratio test among the keypoints of
/// b within radius_px of where the prior predicts each keypoint of a (`predicted[k]`, nullopt
/// when it leaves b's view): the prior narrows the search, so distinctive matches need only
/// be distinctive nearby, and the cost falls with the window (a square of cells around it).
std::vector<std::pair<int, int>> matchFeatures(
    const FrameFeatures& a, const FrameFeatures& b,
    const std::vector<std::optional<cv::Point2f>>& predicted, float radius_px, double ratio);

}  // namespace ukfpano::align::detail
