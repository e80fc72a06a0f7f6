#include "features.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace ukfpano::align::detail {
namespace {

constexpr int kCellPx = 16;
constexpr float kOrbScaleFactor = 1.2f;
constexpr int kOrbLevels = 8;

cv::Ptr<cv::Feature2D> makeDetector(const RegistrationOptions& o, int fast_threshold) {
  switch (o.features) {
    case FeatureKind::kOrb:
      // Edge threshold and patch size at ORB's defaults (31).
      return cv::ORB::create(o.max_features, kOrbScaleFactor, kOrbLevels, 31, 0, 2,
                             cv::ORB::HARRIS_SCORE, 31, fast_threshold);
    case FeatureKind::kAkaze:
      return cv::AKAZE::create();
    case FeatureKind::kSift:
      return cv::SIFT::create(o.max_features);
  }
  return {};
}

/// The two smallest distances so far and the index of the nearest.
struct NearestTwo {
  double best = std::numeric_limits<double>::max();
  double second = std::numeric_limits<double>::max();
  int index = -1;
  void offer(double d, int i) {
    if (d < best) {
      second = best;
      best = d;
      index = i;
    } else if (d < second) {
      second = d;
    }
  }
};

/// Offers the Hamming distances from `query` to train rows [first, last) of `Words` 64-bit
/// words each: a count known at compile time unrolls the loop (ORB's 256 bits: 4 words).
template <int Words>
inline void nearestBinaryRows(const std::uint64_t* query, const std::uint64_t* train, int words,
                              int first, int last, NearestTwo& n) {
  const int count = Words > 0 ? Words : words;
  for (int t = first; t < last; ++t) {
    const std::uint64_t* d = train + std::size_t(t) * std::size_t(count);
    int dist = 0;
    for (int w = 0; w < count; ++w) dist += std::popcount(query[w] ^ d[w]);
    if (dist < n.second) n.offer(dist, t);
  }
}

/// Debian's OpenCV counts bits without the POPCNT instruction (8.8 ms per million 32-byte
/// distances on this project's CI machines, against 1.4 ms with it): this loop is cloned for
/// POPCNT and picked at run time, with the portable version as the fallback.
__attribute__((target_clones("popcnt", "default"))) void nearestBinary(const std::uint64_t* query,
                                                                       const std::uint64_t* train,
                                                                       int words, int first,
                                                                       int last, NearestTwo& n) {
  if (words == 4)
    nearestBinaryRows<4>(query, train, words, first, last, n);
  else
    nearestBinaryRows<0>(query, train, words, first, last, n);
}

/// The same for float descriptors, squared L2.
void nearestFloat(const cv::Mat& a, int q, const cv::Mat& b, int first, int last, NearestTwo& n) {
  const float* x = a.ptr<float>(q);
  for (int t = first; t < last; ++t) {
    const float* y = b.ptr<float>(t);
    double dist = 0;
    for (int k = 0; k < a.cols; ++k) dist += double(x[k] - y[k]) * double(x[k] - y[k]);
    n.offer(dist, t);
  }
}

/// OpenCV's ORB returns a keypoint found at pyramid level l as its level coordinates times
/// 1.2^l; the level image is cvRound(W / 1.2^l) wide, resized with centre-aligned pixels, so
/// the level-0 position is (x_l + 0.5) W / W_l - 0.5. The difference is a scale about the
/// frame's corner of up to 0.3 % and a shift of up to 1.3 px per level. Corrected, registration
/// through the true fisheye of the self-calibration test gets 0.009 deg instead of 0.021 deg.
void centreAlignOrbLevels(std::vector<cv::KeyPoint>& keypoints, int width, int height) {
  for (cv::KeyPoint& k : keypoints) {
    if (k.octave <= 0) continue;
    const double scale = std::pow(double(kOrbScaleFactor), k.octave);
    const double level_w = std::round(width / scale), level_h = std::round(height / scale);
    k.pt.x = float((k.pt.x / scale + 0.5) * width / level_w - 0.5);
    k.pt.y = float((k.pt.y / scale + 0.5) * height / level_h - 0.5);
  }
}

}  // namespace

DetectedFeatures detectRaw(const std::uint8_t* rgba, int width, int height,
                           const RegistrationOptions& o) {
  const cv::Mat frame(height, width, CV_8UC4, const_cast<std::uint8_t*>(rgba));
  cv::Mat grey;
  cv::cvtColor(frame, grey, cv::COLOR_RGBA2GRAY);
  DetectedFeatures d;
  d.width = width;
  d.height = height;
  std::vector<cv::KeyPoint> keypoints;
  makeDetector(o, o.fast_threshold)
      ->detectAndCompute(grey, cv::noArray(), keypoints, d.descriptors);
  // A low-texture frame (sky, water, a dark forest) gets a second, more sensitive pass.
  if (o.features == FeatureKind::kOrb && int(keypoints.size()) < o.max_features / 2 &&
      o.low_texture_fast_threshold < o.fast_threshold) {
    keypoints.clear();
    makeDetector(o, o.low_texture_fast_threshold)
        ->detectAndCompute(grey, cv::noArray(), keypoints, d.descriptors);
  }
  d.x.reserve(keypoints.size());
  d.y.reserve(keypoints.size());
  d.size.reserve(keypoints.size());
  d.octave.reserve(keypoints.size());
  for (const cv::KeyPoint& k : keypoints) {
    d.x.push_back(k.pt.x);
    d.y.push_back(k.pt.y);
    d.size.push_back(k.size);
    d.octave.push_back(k.octave);
  }
  return d;
}

FrameFeatures finishFeatures(const DetectedFeatures& d, const RegistrationOptions& o) {
  const int width = d.width, height = d.height;
  std::vector<cv::KeyPoint> keypoints(d.count());
  for (std::size_t k = 0; k < d.count(); ++k) {
    keypoints[k].pt = {d.x[k], d.y[k]};
    keypoints[k].size = d.size[k];
    keypoints[k].octave = d.octave[k];
  }
  FrameFeatures f;
  f.descriptors = d.descriptors;
  // Only where the lens is estimated, for now: elsewhere it would move today's figures
  // (docs/registration.md#lens-self-calibration).
  if (o.features == FeatureKind::kOrb && o.calibrate)
    centreAlignOrbLevels(keypoints, width, height);
  float smallest = std::numeric_limits<float>::max();
  for (const cv::KeyPoint& k : keypoints) smallest = std::min(smallest, k.size);
  f.cell_cols = (width + kCellPx - 1) / kCellPx;
  f.cell_rows = (height + kCellPx - 1) / kCellPx;
  auto cellOf = [&](const cv::KeyPoint& k) {
    const int cx = std::clamp(int(k.pt.x) / kCellPx, 0, f.cell_cols - 1);
    const int cy = std::clamp(int(k.pt.y) / kCellPx, 0, f.cell_rows - 1);
    return cy * f.cell_cols + cx;
  };
  std::vector<int> order(keypoints.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = int(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return cellOf(keypoints[std::size_t(a)]) < cellOf(keypoints[std::size_t(b)]);
  });
  f.cell_start.assign(std::size_t(f.cell_cols * f.cell_rows) + 1, 0);
  for (const cv::KeyPoint& k : keypoints) ++f.cell_start[std::size_t(cellOf(k)) + 1];
  for (std::size_t c = 1; c < f.cell_start.size(); ++c) f.cell_start[c] += f.cell_start[c - 1];
  cv::Mat sorted(f.descriptors.rows, f.descriptors.cols, f.descriptors.type());
  for (std::size_t i = 0; i < order.size(); ++i) {
    const cv::KeyPoint& k = keypoints[std::size_t(order[i])];
    f.px.push_back(k.pt);
    f.scale.push_back(smallest > 0 ? k.size / smallest : 1.0f);
    f.descriptors.row(order[i]).copyTo(sorted.row(int(i)));
  }
  f.descriptors = sorted;
  if (f.descriptors.depth() == CV_8U && !keypoints.empty()) {
    f.words = (f.descriptors.cols + 7) / 8;
    f.bits.assign(std::size_t(f.descriptors.rows) * std::size_t(f.words), 0);
    for (int r = 0; r < f.descriptors.rows; ++r)
      std::memcpy(f.bits.data() + std::size_t(r) * std::size_t(f.words), f.descriptors.ptr(r),
                  std::size_t(f.descriptors.cols));
  }
  return f;
}

FrameFeatures detectFeatures(const std::uint8_t* rgba, int width, int height,
                             const RegistrationOptions& o) {
  return finishFeatures(detectRaw(rgba, width, height, o), o);
}

std::vector<std::pair<int, int>> matchFeatures(
    const FrameFeatures& a, const FrameFeatures& b,
    const std::vector<std::optional<cv::Point2f>>& predicted, float radius_px, double ratio) {
  std::vector<std::pair<int, int>> out;
  if (a.size() < 2 || b.size() < 2) return out;
  const bool binary = a.words > 0 && a.words == b.words;
  for (std::size_t q = 0; q < a.size(); ++q) {
    if (!predicted[q]) continue;
    const cv::Point2f p = *predicted[q];
    const int x0 = std::max(0, int(std::floor((p.x - radius_px) / kCellPx)));
    const int x1 = std::min(b.cell_cols - 1, int(std::floor((p.x + radius_px) / kCellPx)));
    const int y0 = std::max(0, int(std::floor((p.y - radius_px) / kCellPx)));
    const int y1 = std::min(b.cell_rows - 1, int(std::floor((p.y + radius_px) / kCellPx)));
    if (x0 > x1 || y0 > y1) continue;
    NearestTwo n;
    for (int cy = y0; cy <= y1; ++cy) {
      const int first = b.cell_start[std::size_t(cy * b.cell_cols + x0)];
      const int last = b.cell_start[std::size_t(cy * b.cell_cols + x1) + 1];
      if (binary)
        nearestBinary(a.bits.data() + q * std::size_t(a.words), b.bits.data(), a.words, first, last,
                      n);
      else
        nearestFloat(a.descriptors, int(q), b.descriptors, first, last, n);
    }
    // Ratio test on distances (Hamming) or squared distances (L2).
    const double r = binary ? ratio : ratio * ratio;
    if (n.index >= 0 && n.second < std::numeric_limits<double>::max() && n.best < r * n.second)
      out.emplace_back(int(q), n.index);
  }
  return out;
}

}  // namespace ukfpano::align::detail
