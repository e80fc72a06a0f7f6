# ukfpano::align: registration of the camera against the IMU (clock offset; image registration).
ukfpano_library(align
  src/time_offset.cpp
)
target_link_libraries(ukfpano_align PUBLIC ukfpano::filter ukfpano::render)
