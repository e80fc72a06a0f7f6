#pragma once
/// A built-in equirectangular world for the demo and tests (no input files): sky with clouds,
/// a mountain horizon, textured ground and coloured landmarks, so that every view direction
/// has structure for rendering and alignment to work with. Deterministic.
#include "ukfpano/core/image.hpp"

namespace ukfpano::sim {

/// width x width / 2, RGBA (alpha 255).
Rgba8Image proceduralWorld(int width);

}  // namespace ukfpano::sim
