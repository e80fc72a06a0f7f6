#!/usr/bin/env bash
# Packs a built ukfpano and the shared libraries it loads into one archive that a machine
# without Debian's packages can run (the `device` tool's GPU machines: a CUDA image with the
# NVIDIA Vulkan driver and nothing of OpenCV, Ceres or matio). The C and C++ runtimes and the
# Vulkan driver are the target's own; everything else comes along, the Vulkan loader included.
#
#   bench/device/bundle.sh [BUILD_DIR] [OUT_DIR]     (defaults: build, .device)
#
# OUT_DIR/ukfpano.tar.xz is what bench/device/measure.sh unpacks. OUT_DIR should be ignored by
# git (`echo /.device/ >> .git/info/exclude`) and named in the device call's carry.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
out=${2:-$root/.device}
exe=$build/apps/ukfpano
[ -x "$exe" ] || { echo "bundle.sh: no $exe; build the release preset first" >&2; exit 1; }

stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage/ukfpano/lib" "$out"
strip -o "$stage/ukfpano/ukfpano" "$exe"
# The target's own: glibc's libraries, the dynamic loader, and the GCC runtime (newer there,
# and its driver links against them).
own='^(linux-vdso|ld-linux|libc|libm|libdl|libpthread|librt|libresolv|libstdc\+\+|libgcc_s)\.'
ldd "$exe" | awk '$3 ~ /^\// {print $1, $3}' | while read -r name path; do
  [[ $name =~ $own ]] || cp -L "$path" "$stage/ukfpano/lib/$name"
done
tar -C "$stage" -cJf "$out/ukfpano.tar.xz" ukfpano
echo "bundle.sh: $out/ukfpano.tar.xz, $(du -h "$out/ukfpano.tar.xz" | cut -f1)," \
  "$(ls "$stage/ukfpano/lib" | wc -l) libraries"
