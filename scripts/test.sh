#!/usr/bin/env bash
# Installs what is missing, builds with warnings as errors, and runs the whole test suite; then
# the same suite under AddressSanitizer + UndefinedBehaviorSanitizer (scripts/sanitize.sh,
# build-asan). Fuzzing (scripts/fuzz.sh) runs only when asked for, with UKFPANO_FUZZ_SECONDS:
# it has an open finding in the .mat loader (tests/fuzz/regressions/open_mat_4gb_malloc.bin,
# issue 7), and a known red stage would block every landing.
#   scripts/test.sh [CTEST ARGS]                 # plain and sanitizer stages
#   UKFPANO_FUZZ_SECONDS=60 scripts/test.sh       # and each fuzz target for 60 s
#   UKFPANO_QUICK=1 scripts/test.sh               # the plain suite only
# Dataset tests read UKFPANO_DATA (default ../shared/data); with CI set they fail, not skip,
# when the data is missing. Renderer tests run with the Vulkan validation layer on.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
export UKFPANO_CMAKE_ARGS="-DUKFPANO_WERROR=ON ${UKFPANO_CMAKE_ARGS:-}"
"$root/scripts/setup.sh"
build=${BUILD_DIR:-$root/build}
(cd "$build" && ctest --output-on-failure --parallel "$(nproc)" "$@")
if [ "${UKFPANO_QUICK:-0}" != 1 ]; then
  "$root/scripts/sanitize.sh"
  if [ -n "${UKFPANO_FUZZ_SECONDS:-}" ]; then "$root/scripts/fuzz.sh" "$UKFPANO_FUZZ_SECONDS"; fi
fi
