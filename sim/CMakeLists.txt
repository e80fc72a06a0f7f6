# ukfpano_sim: generators for the demo, tests and benchmarks (IMU simulator, procedural world,
# camera-frame synthesis). Not installed: the libraries a user links never carry test data.
add_library(ukfpano_sim STATIC
  src/imu_simulator.cpp
  src/procedural_world.cpp
  src/synth_cpu.cpp
  src/synth_gpu.cpp
)
add_library(ukfpano::sim ALIAS ukfpano_sim)
target_compile_features(ukfpano_sim PUBLIC cxx_std_20)
target_include_directories(ukfpano_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ukfpano_sim PUBLIC ukfpano::filter ukfpano::render
  PRIVATE ukfpano_shaders)
ukfpano_warnings(ukfpano_sim)
target_compile_options(ukfpano_sim PRIVATE -Wno-missing-field-initializers)
