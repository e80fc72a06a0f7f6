#pragma once
/// Per-tile frame lists: which frames can cover which tile of a panorama region. Both the GPU
/// and the CPU renderer loop over a tile's list only, so no frame is tested at a pixel it
/// cannot reach.
#include <cstdint>
#include <vector>

#include "ukfpano/render/composite.hpp"

namespace ukfpano::render {

/// Tile edge in pixels of the binning grid (the shader's workgroup covers one tile).
constexpr int kTileWidth = 32;
constexpr int kTileHeight = 32;

struct TileBins {
  int tiles_x = 0;
  int tiles_y = 0;
  /// Entries of tile t are entries[offsets[t] .. offsets[t + 1]), oldest first; an entry is an
  /// index into the job's frame_index.
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> entries;
  std::size_t tileCount() const { return std::size_t(tiles_x) * std::size_t(tiles_y); }
};

/// Conservative: each tile is bounded by a cone (its centre direction and the largest angle to
/// a corner pixel centre), each frame by the four planes of a pyramid containing its field of
/// view; a tile is listed when its cone meets all four half-spaces. Frames are first culled to
/// the rows and columns of their angular footprint (wrapping at the +-180 deg seam, all
/// columns when the footprint contains a pole).
TileBins binFrames(const CompositeJob& job, const Region& region);

/// Mean and sum of list lengths, for statistics ("pixel-frame samples").
std::uint64_t binnedSamples(const TileBins& bins, const Region& region);

}  // namespace ukfpano::render
