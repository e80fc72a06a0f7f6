#!/usr/bin/env bash
# Installs every Debian 12 package ukfpano needs (skipping what is present) and the Python
# build tools into .venv (below), then configures and builds the `release` preset into ./build.
# Idempotent: a second run installs nothing and rebuilds incrementally.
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
  python3-dev python3-venv python3-numpy python3-pytest python3-matplotlib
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

# The Python module (`pip install .`, docs/python.md) is built by scikit-build-core with
# nanobind, both from PyPI, into a virtual environment of Debian's Python (/usr/bin/python3:
# its numpy, pytest and matplotlib are the packages above; Debian's pip refuses system-wide
# installs). Installed once, so a test run downloads nothing (pip install --no-build-isolation).
venv="$root/.venv"
[ -x "$venv/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$venv"
if ! "$venv/bin/python" -c "import nanobind, scikit_build_core" 2>/dev/null; then
  echo "setup: installing nanobind and scikit-build-core into .venv" >&2
  "$venv/bin/pip" install -q "nanobind==3.1.0" "scikit-build-core==1.2.0"
fi

[ "${1:-}" = "--packages-only" ] && exit 0
cd "$root"
cmake --preset release >/dev/null
cmake --build --preset release --parallel "$(nproc)"
