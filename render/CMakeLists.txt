find_package(Vulkan REQUIRED)
find_package(glm REQUIRED)

add_library(ukfpano_render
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
  src/panorama.cpp
  src/prefilter.cpp
)
add_library(ukfpano::render ALIAS ukfpano_render)
target_compile_features(ukfpano_render PUBLIC cxx_std_20)
target_include_directories(ukfpano_render PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(ukfpano_render PUBLIC ukfpano::core ukfpano::filter Vulkan::Vulkan glm::glm
  PRIVATE $<BUILD_INTERFACE:ukfpano_shaders>)
ukfpano_warnings(ukfpano_render)
# Vulkan create-info structs are written `VkXCreateInfo info{VK_STRUCTURE_TYPE_X};`: the rest is
# value-initialised by the language, which -Wextra would flag member by member.
target_compile_options(ukfpano_render PRIVATE -Wno-missing-field-initializers)
