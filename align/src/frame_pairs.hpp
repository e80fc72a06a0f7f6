#pragma once
/// Candidate frame pairs from the prior rotations: frames whose fields of view overlap.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "lens.hpp"
#include "ukfpano/align/pair_options.hpp"

namespace ukfpano::align::detail {

struct FramePair {
  std::uint32_t i = 0, j = 0;  ///< i < j, indices into the rotations given
  double overlap = 0;          ///< the larger of the two directions' overlap fractions
};

/// Each frame's best_partners best-overlapping partners and random_partners random others
/// among those overlapping by at least min_overlap, each pair once, sorted by (i, j); the
/// same for any thread count (0: one per core), `seed` drawing the random ones.
/// `overlapping[k]` is set when frame k overlaps any other.
std::vector<FramePair> candidatePairs(const std::vector<Eigen::Matrix3d>& R_world_cam,
                                      const Lens& lens, const PairOptions& o, unsigned threads,
                                      std::uint32_t seed, std::vector<bool>& overlapping);

}  // namespace ukfpano::align::detail
