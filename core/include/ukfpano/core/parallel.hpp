#pragma once
/// A minimal parallel loop for the CPU paths (reference renderer, synthesis, alignment).
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace ukfpano {

/// body(i) for every i in [0, count), on `threads` threads (0: one per core); indices are
/// handed out one at a time, so uneven items balance.
template <typename Body>
void parallelFor(std::size_t count, unsigned threads, const Body& body) {
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i; (i = next++) < count;) body(i);
  };
  const unsigned n = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::jthread> pool;
  for (unsigned i = 1; i < n; ++i) pool.emplace_back(worker);
  worker();
}

}  // namespace ukfpano
