#!/usr/bin/env bash
# The whole test suite built with AddressSanitizer + UndefinedBehaviorSanitizer in its own
# build folder (default build-asan), Vulkan validation on as always: any sanitizer report
# fails the test that triggered it. Leak reports from the Vulkan driver stack (Mesa's
# lavapipe, LLVM, the loader and validation layer are not ours) are suppressed in
# tests/sanitizers/lsan.supp; leaks in ukfpano code are not.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
export BUILD_DIR=${SANITIZE_BUILD_DIR:-$root/build-asan}
export UKFPANO_CMAKE_ARGS="-DUKFPANO_WERROR=ON -DCMAKE_BUILD_TYPE=Release \
-DUKFPANO_SANITIZE=address,undefined"
"$root/scripts/setup.sh"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0
cd "$BUILD_DIR"
ctest --output-on-failure --parallel "$(nproc)" "$@"
