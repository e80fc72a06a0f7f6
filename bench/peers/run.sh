#!/usr/bin/env bash
# Peers benchmark: estimation (imufusion, ahrs, filterpy), stitching (OpenCV, Hugin nona) and
# image registration (OpenCV's stitching pipeline) against ukfpano on the same inputs, in one
# go; regenerates docs/benchmarks.md.
#   bench/peers/run.sh            # full run (grid-tuned gains; several minutes)
#   bench/peers/run.sh --quick    # one gain per peer
# Creates its own virtualenv (PEERS_VENV, default bench/peers/.venv) from PyPI, installs
# python3-venv and hugin-tools with apt-get when missing, and builds ukfpano if needed.
# The dataset comes from UKFPANO_DATA (default ../shared/data).
# The command line recorded in docs/benchmarks.md names paths relative to the repository root
# (peers.py rewrites them; folders outside the repository and its siblings become <work>/NAME),
# so the committed doc names no machine's folders.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${BUILD_DIR:-$root/build}
data=${UKFPANO_DATA:-$root/../shared/data}
venv=${PEERS_VENV:-$root/bench/peers/.venv}
work=${PEERS_WORK:-$build/peers}

missing=()
for p in python3-venv hugin-tools; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
[ -x "$build/apps/ukfpano" ] || "$root/scripts/setup.sh"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q -r "$root/bench/peers/requirements.txt"

summary=$("$build/apps/ukfpano" bench render --cpu-repeats 1 --json 2>/dev/null | "$venv/bin/python" -c '
import json, sys
d = json.load(sys.stdin)
r = d["results"][0]
print("1000 frames into 4096x2048 feather in %.2f s (%.0f M samples/s), %.1fx the CPU reference, roofline %.2f s, on %s." % (
    r["gpu"]["median_s"], r["gpu"]["samples_per_s"] / 1e6, r["cpu_reference"]["gpu_speedup"],
    r["roofline"]["median_s"], d["device"]))')
# Image registration: ukfpano's row comes from `bench refine`, where this build has it.
refine=()
if "$build/apps/ukfpano" bench --help | grep -E '^ +refine ' >/dev/null; then
  mkdir -p "$work"
  "$build/apps/ukfpano" bench refine --json > "$work/refine.json"
  refine=(--bench-refine-json "$work/refine.json")
fi
"$venv/bin/python" "$root/bench/peers/peers.py" --ukfpano "$build/apps/ukfpano" --data "$data" \
  --work "$work" --out "$root/docs/benchmarks.md" --render-summary "$summary" "${refine[@]}" "$@"
