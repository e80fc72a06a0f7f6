#!/usr/bin/env bash
# Installs what is missing, builds with warnings as errors, and runs the whole test suite.
# Dataset tests read UKFPANO_DATA (default ../shared/data); with CI set they fail, not skip,
# when the data is missing.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
export UKFPANO_CMAKE_ARGS="-DUKFPANO_WERROR=ON ${UKFPANO_CMAKE_ARGS:-}"
"$root/scripts/setup.sh"
build=${BUILD_DIR:-$root/build}
cd "$build"
ctest --output-on-failure --parallel "$(nproc)" "$@"
