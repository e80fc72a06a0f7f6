# ukfpano::core: contracts, results, images and the stopwatch. Header-only, no dependencies.
add_library(ukfpano_core INTERFACE)
add_library(ukfpano::core ALIAS ukfpano_core)
target_compile_features(ukfpano_core INTERFACE cxx_std_20)
target_include_directories(ukfpano_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
