#!/usr/bin/env bash
# Installs every Debian 12 package ukfpano needs (skipping what is present), then configures
# and builds the `release` preset into ./build. Idempotent: a second run installs nothing and
# rebuilds incrementally.
#   scripts/setup.sh                                      # install + build (release preset)
#   UKFPANO_EXTRA_PACKAGES="clang ..." scripts/setup.sh   # more packages (the fuzz stage)
#   scripts/setup.sh --packages-only                      # install, do not build
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libmatio-dev libcli11-dev nlohmann-json3-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-videoio-dev
  libopencv-features2d-dev libceres-dev
  libpng-dev libjpeg-dev libtiff-dev zlib1g-dev
  libvulkan-dev glslang-tools libglm-dev mesa-vulkan-drivers vulkan-validationlayers
  libgtest-dev libbenchmark-dev
  ${UKFPANO_EXTRA_PACKAGES:-}
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

[ "${1:-}" = "--packages-only" ] && exit 0
cd "$root"
cmake --preset release >/dev/null
cmake --build --preset release --parallel "$(nproc)"
