# A tiny outside project against the installed ukfpano (tests/install_consumer/run.sh).
cmake_minimum_required(VERSION 3.25)
project(ukfpano_consumer LANGUAGES CXX)
find_package(ukfpano 0.1 CONFIG REQUIRED)

# ukfpano::filter stands alone: nothing of Vulkan or OpenCV in its link interface.
get_target_property(filter_deps ukfpano::filter INTERFACE_LINK_LIBRARIES)
foreach(dep ${filter_deps})
  if(dep MATCHES "[Vv]ulkan|opencv|glm")
    message(FATAL_ERROR "ukfpano::filter depends on ${dep}")
  endif()
endforeach()
foreach(file shaders/composite.spv filter_params.json calibration.json)
  if(NOT EXISTS ${ukfpano_DATA_DIR}/${file})
    message(FATAL_ERROR "not installed: ${ukfpano_DATA_DIR}/${file}")
  endif()
endforeach()

add_executable(stream_filter stream_filter.cpp)
target_link_libraries(stream_filter PRIVATE ukfpano::filter)
add_executable(render_cpu render_cpu.cpp)
target_link_libraries(render_cpu PRIVATE ukfpano::filter ukfpano::render)
