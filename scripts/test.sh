#!/usr/bin/env bash
# Installs what is missing, builds with warnings as errors, and runs the whole test suite; then
# the same suite under AddressSanitizer + UndefinedBehaviorSanitizer (scripts/sanitize.sh,
# build-asan); then each libFuzzer target for about 60 s (scripts/fuzz.sh, build-fuzz).
#   scripts/test.sh [CTEST ARGS]                 # all three stages
#   UKFPANO_FUZZ_SECONDS=300 scripts/test.sh      # fuzz longer (0: no fuzz stage)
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
  if [ "${UKFPANO_FUZZ_SECONDS:-60}" != 0 ]; then "$root/scripts/fuzz.sh" "${UKFPANO_FUZZ_SECONDS:-60}"; fi
fi
