# Per-target warnings and instrumentation: no global flags (see CONTRIBUTING.md); and the
# one way a folder declares its library.
#   UKFPANO_SANITIZE  e.g. "address,undefined" (the asan preset): every ukfpano target is
#                     compiled with it, and everything linking one is linked with it.
#   UKFPANO_FUZZ      also the libFuzzer targets of tests/fuzz (scripts/fuzz.sh, clang only),
#                     with the libraries they reach instrumented for coverage there.
set(UKFPANO_SANITIZE "" CACHE STRING "sanitizers for every ukfpano target, e.g. address,undefined")
# The numeric libraries (Eigen and Ceres code: no parsing, no pointer arithmetic of their own)
# keep UndefinedBehaviorSanitizer's arithmetic checks (overflow, shifts, division, float casts,
# bounds, enums) but not its pointer checks, which AddressSanitizer covers there (null and
# out-of-bounds access) and which double clang's time on Eigen code (filter: 48 -> 27 s).
# core, io and media, the parsers and I/O the fuzz targets reach, keep every check.
set(UKFPANO_UBSAN_ARITHMETIC_ONLY filter render align sim bench)
set(UKFPANO_UBSAN_POINTER_CHECKS
  alignment,null,object-size,nonnull-attribute,returns-nonnull-attribute,pointer-overflow)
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
endfunction()

# ukfpano_library(NAME SOURCE...): the library of one folder: target ukfpano_NAME, alias
# ukfpano::NAME, C++20, the folder's include/ as its public headers (include/ once installed),
# the warnings above.
function(ukfpano_library name)
  add_library(ukfpano_${name} ${ARGN})
  add_library(ukfpano::${name} ALIAS ukfpano_${name})
  target_compile_features(ukfpano_${name} PUBLIC cxx_std_20)
  target_include_directories(ukfpano_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  ukfpano_warnings(ukfpano_${name})
  if(name IN_LIST UKFPANO_UBSAN_ARITHMETIC_ONLY AND UKFPANO_SANITIZE MATCHES "undefined")
    target_compile_options(ukfpano_${name} PRIVATE -fno-sanitize=${UKFPANO_UBSAN_POINTER_CHECKS})
  endif()
  # Unity build: each batch parses Eigen, OpenCV and Ceres once (CI builds everything twice).
  # A file whose anonymous-namespace types end up in a class of the batch opts out with
  # SKIP_UNITY_BUILD_INCLUSION; helpers two files need live in one private header instead.
  set_target_properties(ukfpano_${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  # Position-independent in every build, so the Python module (a shared object, python/)
  # links the same archives: `pip install .` then reuses the release build tree instead of
  # recompiling the libraries with other flags. -fno-semantic-interposition keeps calls
  # inside a library inlinable, as without -fPIC (these archives are never interposed).
  set_target_properties(ukfpano_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(ukfpano_${name} PRIVATE -fno-semantic-interposition)
endfunction()
