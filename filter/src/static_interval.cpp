#include "ukfpano/filter/detail/static_interval.hpp"

#include <cmath>

namespace ukfpano {

std::optional<StaticInterval> detectInitialStatic(const RawImuLog& log,
                                                  const StaticOptions& options) {
  if (log.size() < 2) return std::nullopt;
  Vec6 tolerance;
  tolerance << Vec6::Constant(options.accel_tolerance_counts).head<3>(),
      Vec6::Constant(options.gyro_tolerance_counts).tail<3>();
  Vec6 sum = log.counts[0];
  std::size_t n = 1;
  int outliers = 0;
  std::size_t end = log.size();
  for (std::size_t k = 1; k < log.size(); ++k) {
    const Vec6 mean = sum / static_cast<double>(n);
    if (((log.counts[k] - mean).cwiseAbs().array() > tolerance.array()).any()) {
      if (++outliers >= options.consecutive_outliers) {
        end = k + 1 - static_cast<std::size_t>(outliers);
        break;
      }
      continue;
    }
    // Outliers of a run shorter than the limit are noise spikes: left out of the mean.
    outliers = 0;
    sum += log.counts[k];
    ++n;
  }
  if (log.t[end - 1] - log.t[0] < options.min_duration_s) return std::nullopt;
  StaticInterval s;
  s.first = 0;
  s.count = end;
  s.t_start = log.t[0];
  s.t_end = log.t[end - 1];
  for (std::size_t k = 0; k < end; ++k) s.mean_counts += log.counts[k];
  s.mean_counts /= static_cast<double>(end);
  for (std::size_t k = 0; k < end; ++k)
    s.stddev_counts += (log.counts[k] - s.mean_counts).cwiseAbs2();
  s.stddev_counts = (s.stddev_counts / static_cast<double>(end)).cwiseSqrt();
  return s;
}

}  // namespace ukfpano
