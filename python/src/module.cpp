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

InArray<std::uint8_t> cameraFrames(nb::handle frames, const render::CameraModel& camera) {
  InArray<std::uint8_t> f = asArray<std::uint8_t>(frames, "frames", {-1, -1, -1, -1}, "KHWC");
  const std::size_t h = f.shape(1), w = f.shape(2), c = f.shape(3);
  if (c != 3 && c != 4)
    throw nb::value_error(("frames: expected shape (K, H, W, 3) or (K, H, W, 4), got " +
                           text(nb::str(frames.attr("shape"))))
                              .c_str());
  if (h != std::size_t(camera.height) || w != std::size_t(camera.width))
    throw nb::value_error(("frames: frames are " + std::to_string(w) + " x " + std::to_string(h) +
                           " but the camera model is for " + std::to_string(camera.width) + " x " +
                           std::to_string(camera.height))
                              .c_str());
  return f;
}

void copyFrames(const InArray<std::uint8_t>& f, FrameStack& stack) {
  const std::size_t k = f.shape(0), h = f.shape(1), w = f.shape(2);
  stack.width = int(w);
  stack.height = int(h);
  const std::uint8_t* src = f.data();
  if (f.shape(3) == 4) {
    stack.rgba.assign(src, src + k * h * w * 4);
    return;
  }
  stack.rgba.resize(k * h * w * 4);
  for (std::size_t p = 0; p < k * h * w; ++p) {
    std::copy(src + 3 * p, src + 3 * p + 3, stack.rgba.begin() + std::ptrdiff_t(4 * p));
    stack.rgba[4 * p + 3] = 255;
  }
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
