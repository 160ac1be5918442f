#!/usr/bin/env bash
# Installs the Debian 12 packages tandem needs. Idempotent: only missing packages are installed,
# so a second run costs one dpkg query. Run as root (or with sudo available).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev                  # real-time core: the only dependency
  libcli11-dev nlohmann-json3-dev # command line, parameter files
  linux-libc-dev                 # <linux/can.h>: the SocketCAN transport
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox                    # figures for reports
  clang libclang-rt-14-dev       # libFuzzer targets of fuzz/ (make test-fuzz)
  libmujoco-dev libqhull-dev libgl-dev   # level-2 simulation (qhull/gl: Debian's mujoco CMake config needs them)
  gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm   # Cortex-M4F build of the core, run under QEMU
  libstdc++-arm-none-eabi-newlib  # C++ headers (<cmath>, ...) for the Cortex-M4F build: Eigen needs them
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
