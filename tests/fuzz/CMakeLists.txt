# libFuzzer targets (clang), built with the suite by the asan preset (UKFPANO_FUZZ=ON) and run
# by scripts/fuzz.sh. The libraries they reach are compiled with coverage instrumentation, which
# guides the fuzzer; the suite's other code is not, so the sanitizer stage's tests do not pay
# for it.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "UKFPANO_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()
foreach(library IN ITEMS ukfpano_filter ukfpano_io ukfpano_media)
  target_compile_options(${library} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()
function(ukfpano_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  ukfpano_warnings(${name})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
ukfpano_fuzz_target(fuzz_mat ukfpano::io)
ukfpano_fuzz_target(fuzz_csv ukfpano::io)
ukfpano_fuzz_target(fuzz_image ukfpano::media ukfpano::io)
ukfpano_fuzz_target(fuzz_json ukfpano::io)
ukfpano_fuzz_target(fuzz_mp4 ukfpano::io)

# Regenerates the committed seed corpus (see make_seeds.cpp); not run by scripts/fuzz.sh.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO_SEEDS REQUIRED IMPORTED_TARGET matio)
add_executable(fuzz_make_seeds make_seeds.cpp)
target_include_directories(fuzz_make_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(fuzz_make_seeds PRIVATE ukfpano::io ukfpano::media PkgConfig::MATIO_SEEDS)
ukfpano_warnings(fuzz_make_seeds)
