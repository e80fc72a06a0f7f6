#pragma once
/// The parts of the module `ukfpano._ukfpano`, one per library (module.cpp calls them).
#include <nanobind/nanobind.h>

#include "arrays.hpp"
#include "ukfpano/core/image.hpp"
#include "ukfpano/render/geometry.hpp"

namespace ukfpano::python {

namespace nb = nanobind;

void bindErrors(nb::module_& m);
void bindFilter(nb::module_& m);
void bindIo(nb::module_& m);
void bindRender(nb::module_& m);
void bindAlign(nb::module_& m);

/// `frames` as a (K, H, W, 3 or 4) uint8 array of the camera's frame size; TypeError or
/// ValueError naming the argument otherwise.
InArray<std::uint8_t> cameraFrames(nb::handle frames, const render::CameraModel& camera);

/// The array's pixels into `stack` (its size set, RGB given alpha 255); no Python objects are
/// touched, so it may run with the GIL released.
void copyFrames(const InArray<std::uint8_t>& frames, FrameStack& stack);

}  // namespace ukfpano::python
