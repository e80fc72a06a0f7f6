# ukfpano_sim: generators for the demo, tests and benchmarks (IMU simulator, procedural world,
# camera-frame synthesis). Not installed: the libraries a user links never carry test data.
ukfpano_library(sim STATIC
  src/imu_simulator.cpp
  src/procedural_world.cpp
  src/synth_cpu.cpp
  src/photometric_frames.cpp
  src/synth_gpu.cpp
)
target_link_libraries(ukfpano_sim PUBLIC ukfpano::filter ukfpano::render
  PRIVATE ukfpano_shaders)
target_compile_options(ukfpano_sim PRIVATE -Wno-missing-field-initializers)
# A lambda of its Impl captures an anonymous-namespace type, which a unity batch would flag
# (-Wsubobject-linkage).
set_source_files_properties(src/synth_gpu.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
