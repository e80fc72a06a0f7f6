# The benchmark harnesses behind `ukfpano bench` (figures, never tests; not installed), and
# the Google Benchmark micro-benchmarks when libbenchmark-dev is present.
find_package(nlohmann_json 3.10 REQUIRED)
ukfpano_library(bench STATIC
  src/estimate_bench.cpp
  src/render_bench.cpp
  src/refine_bench.cpp
  src/pipeline_bench.cpp
)
target_link_libraries(ukfpano_bench PUBLIC ukfpano::render ukfpano::align
  nlohmann_json::nlohmann_json PRIVATE ukfpano::io ukfpano::media ukfpano::sim)

if(NOT UKFPANO_BUILD_BENCHMARKS)
  return()
endif()
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found: micro-benchmarks not built")
  return()
endif()
add_executable(ukfpano_micro_benchmarks micro_benchmarks.cpp)
target_link_libraries(ukfpano_micro_benchmarks PRIVATE ukfpano::filter ukfpano::render
  ukfpano::sim benchmark::benchmark)
ukfpano_warnings(ukfpano_micro_benchmarks)
