# ukfpano::align: registration of the camera against the IMU (clock offset; image registration).
add_library(ukfpano_align
  src/time_offset.cpp
)
add_library(ukfpano::align ALIAS ukfpano_align)
target_compile_features(ukfpano_align PUBLIC cxx_std_20)
target_include_directories(ukfpano_align PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(ukfpano_align PUBLIC ukfpano::filter ukfpano::render)
ukfpano_warnings(ukfpano_align)
