cmake_minimum_required(VERSION 3.25)
project(ukfpano VERSION 0.1.0 LANGUAGES CXX)

option(UKFPANO_WERROR "Treat compiler warnings as errors" OFF)
option(UKFPANO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(UKFPANO_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ON)
# Off (the asan preset), the program and the tests that run it (label cli) are left out: the
# sanitizer stage leaves those to the release stage.
option(UKFPANO_BUILD_CLI "Build the ukfpano program" ON)
option(UKFPANO_PYTHON "Build the Python module (python/; `pip install .` turns it on)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(UkfpanoWarnings)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(core)
add_subdirectory(filter)
add_subdirectory(io)
add_subdirectory(shaders)
add_subdirectory(render)
add_subdirectory(align)
add_subdirectory(media)
add_subdirectory(sim)
# The harnesses behind `ukfpano bench`: for the program, the micro-benchmarks and the tests that
# score with them (the sanitizer build has none of these).
if(UKFPANO_BUILD_CLI OR UKFPANO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(UKFPANO_BUILD_CLI)
  add_subdirectory(apps)
endif()

add_subdirectory(examples/embed_stage)
include(UkfpanoInstall)
if(UKFPANO_PYTHON)
  add_subdirectory(python)
endif()

if(UKFPANO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(UKFPANO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
