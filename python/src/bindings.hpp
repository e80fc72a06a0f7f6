#pragma once
/// The parts of the module `ukfpano._ukfpano`, one per library (module.cpp calls them).
#include <nanobind/nanobind.h>

#include "ukfpano/render/geometry.hpp"

namespace ukfpano::python {

namespace nb = nanobind;

void bindErrors(nb::module_& m);
void bindFilter(nb::module_& m);
void bindIo(nb::module_& m);
void bindRender(nb::module_& m);
void bindAlign(nb::module_& m);

/// ValueError naming `name` unless the frames (K, H, W, C) are of the camera's size.
void requireFramesFit(const char* name, std::size_t height, std::size_t width,
                      const render::CameraModel& camera);

}  // namespace ukfpano::python
