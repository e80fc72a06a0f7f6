#pragma once
/// Wall-clock time of a piece of work, for progress lines and reported stage times.
#include <chrono>

namespace ukfpano {

/// Monotonic (steady_clock): unaffected by changes of the system time.
class Stopwatch {
 public:
  Stopwatch() : start_(Clock::now()) {}
  void restart() { start_ = Clock::now(); }
  /// Seconds since construction or the last restart().
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

}  // namespace ukfpano
