#pragma once
/// What the CPU and the GPU synthesiser share.
#include "ukfpano/sim/synth.hpp"

namespace ukfpano::sim {

/// Checks the job's contract (a world, one rotation per timestamp, supersample >= 1) and
/// returns its frames zeroed, stamped with job.ts, ready to be filled.
FrameStack framesFor(const SynthJob& job);

}  // namespace ukfpano::sim
