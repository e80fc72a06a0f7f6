#include "ukfpano/filter/faults.hpp"

#include <algorithm>
#include <cmath>

namespace ukfpano {
namespace {

bool rotatingDuring(const RawImuLog& log, const Vec6& rest, std::size_t first, std::size_t end,
                    const FlatLineOptions& o) {
  std::size_t moving = 0;
  for (std::size_t k = first; k < end; ++k) {
    const Vec3 w = (log.counts[k] - rest).tail<3>();
    if (w.cwiseAbs().maxCoeff() > o.moving_gyro_counts) ++moving;
  }
  return static_cast<double>(moving) >= o.accel_moving_fraction * static_cast<double>(end - first);
}

/// Appends interval `[first, end)` of `kind`, merging it into the previous one when adjacent.
void addInterval(std::vector<FaultInterval>& out, const char* source, const char* channel,
                 const char* kind, const std::vector<double>& t, std::size_t first,
                 std::size_t end) {
  if (!out.empty() && out.back().channel == channel && out.back().kind == kind &&
      out.back().first + out.back().count == first) {
    out.back().count = end - out.back().first;
    out.back().t_end = t[end - 1];
    return;
  }
  out.push_back({source, channel, kind, t[first], t[end - 1], first, end - first});
}

}  // namespace

std::vector<FaultInterval> detectImuFlatLines(const RawImuLog& log, const Vec6& rest_counts,
                                              ChannelFaultMask& mask,
                                              const FlatLineOptions& options) {
  mask.assign(log.size(), 0);
  std::vector<FaultInterval> faults;
  const std::size_t n = log.size();
  for (int c = 0; c < kChannelCount; ++c) {
    std::size_t s = 0;
    while (s < n) {
      // Greedy maximal run from s whose values stay within the dither band.
      double lo = log.counts[s][c];
      double hi = lo;
      std::size_t e = s + 1;
      while (e < n) {
        const double v = log.counts[e][c];
        if (std::max(hi, v) - std::min(lo, v) > options.band_counts) break;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        ++e;
      }
      if (log.t[e - 1] - log.t[s] < options.min_duration_s) {
        ++s;
        continue;
      }
      const double level = 0.5 * (lo + hi);
      const bool gyro = c >= kWx;
      const bool fault = gyro ? std::abs(level - rest_counts[c]) > options.gyro_min_offset_counts
                              : rotatingDuring(log, rest_counts, s, e, options);
      if (fault) {
        for (std::size_t k = s; k < e; ++k) mask[k] |= static_cast<std::uint8_t>(1u << c);
        addInterval(faults, "imu", channelName(c), "flat_line", log.t, s, e);
      }
      s = e;
    }
  }
  std::sort(faults.begin(), faults.end(),
            [](const FaultInterval& a, const FaultInterval& b) { return a.t_start < b.t_start; });
  return faults;
}

std::vector<FaultInterval> detectViconFaults(RotationLog& vicon,
                                             const std::vector<Mat3>& matrices,
                                             const ViconFaultOptions& options) {
  const std::size_t n = vicon.size();
  std::vector<const char*> kind(n, nullptr);
  for (std::size_t i = 0; i < n; ++i) {
    const Mat3& R = matrices[i];
    if (!R.allFinite()) {
      kind[i] = "nan";
    } else if ((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() >
                   options.max_orthonormality_error ||
               R.determinant() < 0.0) {
      kind[i] = "not_rotation";
    }
  }
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (kind[i - 1] || kind[i] || kind[i + 1]) continue;
    const Quat& a = vicon.q_world_body[i - 1];
    const Quat& b = vicon.q_world_body[i];
    const Quat& c = vicon.q_world_body[i + 1];
    const double to_prev = angleBetween(a, b);
    const double to_next = angleBetween(b, c);
    // An isolated jump: far from both neighbours, which agree with each other.
    if (to_prev > options.jump_threshold_rad && to_next > options.jump_threshold_rad &&
        angleBetween(a, c) < 0.5 * std::min(to_prev, to_next))
      kind[i] = "jump";
  }
  std::vector<FaultInterval> faults;
  for (std::size_t i = 0; i < n; ++i) {
    vicon.valid[i] = kind[i] == nullptr;
    if (kind[i]) addInterval(faults, "vicon", "rotation", kind[i], vicon.t, i, i + 1);
  }
  return faults;
}

const char* channelName(int channel) {
  static constexpr const char* kNames[] = {"ax", "ay", "az", "wx", "wy", "wz"};
  return channel >= 0 && channel < kChannelCount ? kNames[channel] : "?";
}

}  // namespace ukfpano
