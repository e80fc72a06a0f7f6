# libFuzzer targets (clang): scripts/fuzz.sh configures a separate build with UKFPANO_FUZZ=ON,
# which also compiles the ukfpano libraries with coverage instrumentation
# (cmake/UkfpanoWarnings.cmake).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "UKFPANO_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()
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
