# Micro-benchmarks (Google Benchmark, Debian libbenchmark-dev). Built when the library is
# found; they report figures and are never run as tests.
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found: micro-benchmarks not built")
  return()
endif()
add_executable(ukfpano_micro_benchmarks micro_benchmarks.cpp)
target_link_libraries(ukfpano_micro_benchmarks PRIVATE ukfpano::filter ukfpano::render
  benchmark::benchmark)
ukfpano_warnings(ukfpano_micro_benchmarks)
