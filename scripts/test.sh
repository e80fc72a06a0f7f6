#!/usr/bin/env bash
# The README's test command (.ci/run calls it): installs what is missing, then four stages:
#   1. release: every C++ file as clang-format writes it (.clang-format), the build with
#      warnings as errors, the whole suite (labels: unit, cli, gpu, dataset, slow, install);
#   2. python: the Python module built into stage 1's tree (`pip install .` with build-dir
#      build: only the module compiles) and its pytest suite (python/tests, which also runs
#      docs/python.md's code);
#   3. asan: the in-process suite under ASan + UBSan, built with clang together with the
#      libFuzzer targets (scripts/sanitize.sh), less the slow, install and cli tests, which
#      ran in stage 1 (the ukfpano program is not built there);
#   4. fuzz: each libFuzzer target of stage 3's build for a fixed input count (scripts/fuzz.sh).
#   scripts/test.sh [CTEST ARGS]             # all stages (CTEST ARGS go to stage 1)
#   UKFPANO_QUICK=1 scripts/test.sh          # stages 1 and 2 only
#   UKFPANO_FUZZ_SECONDS=300 scripts/test.sh # fuzz longer (default 30; 0: no fuzz stage)
# Dataset tests read UKFPANO_DATA (default ../shared/data); with CI set they fail, not skip,
# when the data is missing. Renderer tests run with the Vulkan validation layer on.
set -euo pipefail
cd "$(dirname "$0")/.."
fuzz_seconds=${UKFPANO_FUZZ_SECONDS:-30}
extra="clang-format"
if [ "${UKFPANO_QUICK:-0}" != 1 ]; then
  extra="$extra clang libclang-rt-14-dev"
fi
UKFPANO_EXTRA_PACKAGES="$extra" scripts/setup.sh --packages-only

times=()
stage() {  # name command...
  local name=$1 start=$SECONDS
  shift
  echo "== stage $name" >&2
  "$@"
  times+=("$name $((SECONDS - start)) s")
}
release() {
  git ls-files -z '*.cpp' '*.hpp' | xargs -0 clang-format --dry-run --Werror
  cmake --preset release >/dev/null
  cmake --build --preset release --parallel "$(nproc)"
  ctest --preset release --parallel "$(nproc)" "$@"
}
python_stage() {
  # The release preset's tree and generator: the libraries are reused as built (they are
  # position-independent in every build), so only the module and nanobind compile. The build
  # tools are in .venv already (setup.sh): no isolation, no download.
  .venv/bin/pip install -q --no-build-isolation --no-deps --config-settings=build-dir=build .
  .venv/bin/python -m pytest -q -p no:cacheprovider python/tests
}
stage release release "$@"
stage python python_stage
if [ "${UKFPANO_QUICK:-0}" != 1 ]; then
  stage asan scripts/sanitize.sh
  if [ "$fuzz_seconds" != 0 ]; then stage fuzz scripts/fuzz.sh "$fuzz_seconds"; fi
fi
echo "test.sh: stage times: ${times[*]}" >&2
