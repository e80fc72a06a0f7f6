#pragma once
/// Interpolation prefilter for camera frames. Bilinear reconstruction in the renderer blurs:
/// averaged over sub-pixel phases its response at frequency w is below 1 everywhere but DC.
/// A separable 3-tap kernel [-a, 1 + 2a, -a] applied once per frame before upload lifts the
/// mid frequencies back (prefiltered interpolation, Unser 2000, "Sampling - 50 years after
/// Shannon", sec. IV-B). The amount is measured, not derived: see docs/rendering.md.
#include "ukfpano/core/image.hpp"

namespace ukfpano::render {

/// Default `a`: the best measured PSNR on the shared fixture and on synth round trips.
constexpr float kDefaultSharpen = 0.1f;

/// In place, RGB only, borders clamped, rounded back to 8 bits; amount 0 leaves the frames as
/// they are. threads = 0 uses every core.
void sharpenFrames(FrameStack& frames, float amount, unsigned threads = 0);

}  // namespace ukfpano::render
