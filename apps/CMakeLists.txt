find_package(CLI11 REQUIRED)
include(UkfpanoOpenCV)

add_executable(ukfpano
  main.cpp
  inputs.cpp
  cmd_estimate.cpp
  cmd_calibrate.cpp
  cmd_tune.cpp
  cmd_bench.cpp
  cmd_demo.cpp
  rpy_plot.cpp
  render_setup.cpp
  cmd_render.cpp
  video_render.cpp
  streamed_render.cpp
  frame_digest_pass.cpp
  cmd_align.cpp
  refinement.cpp
  lens_calibration.cpp
  cmd_refine.cpp
  cmd_run.cpp
  cmd_evaluate.cpp
  imu_orientation.cpp
  exposure.cpp
)
target_link_libraries(ukfpano PRIVATE ukfpano::filter ukfpano::io ukfpano::render ukfpano::align
  ukfpano::media ukfpano::sim ukfpano_bench ukfpano::opencv CLI11::CLI11)
ukfpano_warnings(ukfpano)
install(TARGETS ukfpano RUNTIME DESTINATION bin)
# Every command instantiates CLI11, nlohmann/json and Eigen code: compiled in two unity
# batches instead of once per file, which halves the CLI's build time (CI builds it twice).
set_target_properties(ukfpano PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
