find_package(Vulkan REQUIRED)
find_package(glm REQUIRED)

ukfpano_library(render
  src/geometry.cpp
  src/composite.cpp
  src/binning.cpp
  src/cpu_renderer.cpp
  src/frame_rotations.cpp
  src/vulkan_error.cpp
  src/vulkan_context.cpp
  src/compute_pipeline.cpp
  src/composite_stage.cpp
  src/gpu_renderer.cpp
  src/renderer.cpp
  src/stitch.cpp
  src/stream_stitch.cpp
  src/panorama.cpp
  src/prefilter.cpp
  src/photometric.cpp
  src/multiband.cpp
  src/band_collapse.cpp
)
target_link_libraries(ukfpano_render PUBLIC ukfpano::core ukfpano::filter Vulkan::Vulkan glm::glm
  PRIVATE $<BUILD_INTERFACE:ukfpano_shaders>)
# Vulkan create-info structs are written `VkXCreateInfo info{VK_STRUCTURE_TYPE_X};`: the rest is
# value-initialised by the language, which -Wextra would flag member by member.
target_compile_options(ukfpano_render PRIVATE -Wno-missing-field-initializers)
