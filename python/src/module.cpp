// `ukfpano._ukfpano`: the extension behind `import ukfpano` (python/ukfpano/__init__.py).
#include <string>

#include "bindings.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/render/vulkan_error.hpp"

namespace ukfpano::python {

void bindErrors(nb::module_& m) {
  // The CLI's error classes (CONTRIBUTING.md#errors), with the same one-line messages: the
  // CLI prints "ukfpano: error: MESSAGE" for each.
  nb::exception<io::InputError>(m, "InputError", PyExc_ValueError);
  nb::exception<render::NoVulkanDevice>(m, "NoVulkanDevice", PyExc_RuntimeError);
  nb::exception<render::VulkanError>(m, "VulkanError", PyExc_RuntimeError);
}

void requireFramesFit(const char* name, std::size_t height, std::size_t width,
                      const render::CameraModel& camera) {
  if (height != std::size_t(camera.height) || width != std::size_t(camera.width))
    throw nb::value_error((std::string(name) + ": frames are " + std::to_string(width) + " x " +
                           std::to_string(height) + " but the camera model is for " +
                           std::to_string(camera.width) + " x " + std::to_string(camera.height))
                              .c_str());
}

}  // namespace ukfpano::python

NB_MODULE(_ukfpano, m) {
  using namespace ukfpano::python;
  m.doc() = "ukfpano: IMU orientation (quaternion UKF) and panoramas, numpy in and out";
  bindErrors(m);
  bindFilter(m);
  bindIo(m);
  bindRender(m);
  bindAlign(m);
}
