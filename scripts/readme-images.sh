#!/usr/bin/env bash
# Regenerates the README's images from the project's own demo (no input files):
#   docs/images/demo-panorama.png  the panorama stitched with the refined UKF rotations
#   docs/images/demo-rpy.png       roll, pitch, yaw: truth, gyro only, UKF
# Usage: scripts/readme-images.sh   (builds first if needed, via scripts/setup.sh)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
[ -x "$build/apps/ukfpano" ] || "$root/scripts/setup.sh"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$build/apps/ukfpano" demo --out-dir "$out" --width 640
mkdir -p "$root/docs/images"
cp "$out/panorama.png" "$root/docs/images/demo-panorama.png"
cp "$out/rpy.png" "$root/docs/images/demo-rpy.png"
echo "readme-images: wrote docs/images/demo-panorama.png and docs/images/demo-rpy.png"
