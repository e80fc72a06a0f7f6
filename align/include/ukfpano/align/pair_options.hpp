#pragma once
/// How frame pairs are chosen from the prior rotations: registration's links and the
/// photometric estimate's samples (align/src/frame_pairs.hpp).

namespace ukfpano::align {

struct PairOptions {
  double min_overlap = 0.15;  ///< of a grid over frame i that frame j sees, by the prior
  int best_partners = 6;
  int random_partners = 3;
  /// A frame whose cone (the optical axes that can overlap its view) holds more frames than
  /// this has the overlap of only sampled_partners of them measured: the nearer half by
  /// relative rotation and a seeded random half of the rest. So a long recording that keeps
  /// returning to the same views costs time linear in its length; below it every frame in the
  /// cone is measured (1113 frames of ESE650 set 1 hold up to 1045).
  int max_measured_partners = 2048;
  int sampled_partners = 256;
};

}  // namespace ukfpano::align
