# Per-target warnings and instrumentation: no global flags (see CONTRIBUTING.md).
#   UKFPANO_SANITIZE  e.g. "address,undefined" (scripts/sanitize.sh): every ukfpano target is
#                     compiled with it, and everything linking one is linked with it.
#   UKFPANO_FUZZ      coverage instrumentation for libFuzzer (scripts/fuzz.sh, clang only).
set(UKFPANO_SANITIZE "" CACHE STRING "sanitizers for every ukfpano target, e.g. address,undefined")
option(UKFPANO_FUZZ "build the libFuzzer targets in tests/fuzz (clang)" OFF)

function(ukfpano_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(UKFPANO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(UKFPANO_SANITIZE)
    # -g1: line tables for the reports' stack traces, at a fraction of full debug info's
    # compile time (Eigen-heavy files).
    target_compile_options(${target} PRIVATE -fsanitize=${UKFPANO_SANITIZE}
      -fno-sanitize-recover=all -fno-omit-frame-pointer -g1)
    target_link_options(${target} PUBLIC -fsanitize=${UKFPANO_SANITIZE})
  endif()
  if(UKFPANO_FUZZ)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()
