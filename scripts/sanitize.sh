#!/usr/bin/env bash
# The suite built with AddressSanitizer + UndefinedBehaviorSanitizer (the `asan` preset:
# clang, build-asan, -O1; clang builds it in about three quarters of gcc's time, and the same
# build holds the libFuzzer targets that scripts/fuzz.sh runs), less the tests labelled slow,
# install or cli: those run once, in the release stage, and the preset does not build the
# ukfpano program (UKFPANO_BUILD_CLI off; the test programs keep ASan but not UBSan:
# tests/CMakeLists.txt says why). Vulkan validation on as always; any sanitizer
# report fails the test that triggered it. Leak reports from the Vulkan driver stack (Mesa's
# lavapipe, LLVM, the loader and the validation layer are not ours) are suppressed in
# tests/sanitizers/lsan.supp; leaks in ukfpano code are not. The sanitizer options are set by
# the `asan` test preset, which also preloads lavapipe: the loader unloads the driver at
# vkDestroyInstance, and a leak whose stack then points into no loaded module cannot be
# matched by the suppressions (seen with mesa-vulkan-drivers 22.3.6-1+deb12u2).
#   scripts/sanitize.sh [CTEST ARGS]
set -euo pipefail
cd "$(dirname "$0")/.."
UKFPANO_EXTRA_PACKAGES="clang libclang-rt-14-dev" scripts/setup.sh --packages-only
cmake --preset asan >/dev/null
cmake --build --preset asan --parallel "$(nproc)"
ctest --preset asan --parallel "$(nproc)" "$@"
