#!/usr/bin/env bash
# libFuzzer on the file loaders (.mat, CSV, .gcsv, EuRoC, images, calibration/parameter JSON,
# GoPro MP4 telemetry), built with clang, ASan and UBSan in build-asan (the `asan` configure
# preset, whose build preset `fuzz` builds only them; the sanitizer stage has built them already),
# starting from the committed seed corpus tests/fuzz/corpus/<target>. Each target runs a fixed
# number of inputs, about SECONDS (default 30: five targets two at a time, about 75 s in
# all) worth on 2 vCPUs, with a fixed seed (UKFPANO_FUZZ_SEED, default 1): the same inputs on
# every machine, so a finding reproduces instead of flickering; 3 x SECONDS caps the time.
# New inputs go to build-asan/corpus, crash inputs to build-asan/findings; any finding fails
# the script (add it as a regression test).
#   scripts/fuzz.sh [SECONDS]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-30}
build=$root/build-asan
UKFPANO_EXTRA_PACKAGES="clang libclang-rt-14-dev" "$root/scripts/setup.sh" --packages-only
targets=(fuzz_mat fuzz_csv fuzz_image fuzz_json fuzz_mp4)
# Inputs per second measured on the 2-vCPU CI machine, two targets at a time, rounded down
# (fuzz_mp4 and fuzz_csv with the .gcsv and EuRoC readers: docs/robustness.md).
declare -A rate=([fuzz_mat]=800 [fuzz_csv]=800 [fuzz_image]=400 [fuzz_json]=1000 [fuzz_mp4]=300)
(cd "$root" && cmake --preset asan >/dev/null && cmake --build --preset fuzz --parallel "$(nproc)")
mkdir -p "$build/findings"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0
status=0
run() {
  local t=$1 runs=$((rate[$1] * seconds)) executed
  mkdir -p "$build/corpus/$t"
  if "$build/tests/fuzz/$t" -seed="${UKFPANO_FUZZ_SEED:-1}" -runs="$runs" \
      -max_total_time=$((3 * seconds)) \
      -timeout=10 -rss_limit_mb=3072 \
      -artifact_prefix="$build/findings/$t-" -print_final_stats=1 \
      "$build/corpus/$t" "$root/tests/fuzz/corpus/$t" >"$build/$t.log" 2>&1; then
    executed=$(grep -E '^stat::number_of_executed_units' "$build/$t.log" | awk '{print $2}')
    echo "fuzz: $t: $executed of $runs inputs, no findings$(
      [ "$executed" -lt "$runs" ] && echo " (stopped at the $((3 * seconds)) s cap)")"
  else
    echo "fuzz: $t: FINDING (see $build/$t.log and $build/findings)" >&2
    tail -40 "$build/$t.log" >&2
    return 1
  fi
}
# Two at a time (CI has 2 cores), the next one starting as soon as either finishes.
running=0
for t in "${targets[@]}"; do
  if [ "$running" -ge 2 ]; then
    wait -n || status=1
    running=$((running - 1))
  fi
  run "$t" &
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do
  wait -n || status=1
  running=$((running - 1))
done
exit $status
