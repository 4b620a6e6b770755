#!/usr/bin/env bash
# Installs the Debian packages lvi_slam needs, only those that are missing (idempotent: a second
# run installs nothing and takes a second). Runs apt-get as root, or through sudo.
set -euo pipefail

packages=(
  build-essential cmake pkg-config ninja-build time  # time: scripts/ci.sh reports CPU per stage
  libeigen3-dev libceres-dev libsuitesparse-dev libopencv-dev
  libgtest-dev libbenchmark-dev libtbb-dev robin-map-dev libnanoflann-dev
  libyaml-cpp-dev libcli11-dev
  python3-dev pybind11-dev python3-numpy python3-pytest  # Python bindings and their pytest suite
  chromium  # the viewer's browser test (headless; Node.js/npm come with the machine)
)
# Extra packages for optional stages, e.g. `LVI_EXTRA_PACKAGES="clang libclang-rt-14-dev"`.
if [ -n "${LVI_EXTRA_PACKAGES:-}" ]; then
  read -r -a extra <<<"$LVI_EXTRA_PACKAGES"
  packages+=("${extra[@]}")
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "[deps] all ${#packages[@]} Debian packages present"
  exit 0
fi

echo "[deps] installing: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
