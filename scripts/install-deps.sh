#!/usr/bin/env bash
# Installs the Debian 12 packages probe builds against. Idempotent: a machine that already has
# every package installs nothing and does not touch the network.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libopenimageio-dev openimageio-tools libopenexr-dev openexr libimath-dev libpng-dev libopencolorio-dev
  libopencv-dev libceres-dev
  libglfw3-dev libglm-dev libepoxy-dev libegl-dev libgl-dev libgl1-mesa-dri libegl-mesa0
  libassimp-dev libimgui-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  xvfb xauth
  clang-format
)
# The clang stages of scripts/test.sh (only where clang++ is installed) link libFuzzer and the
# sanitizer runtimes, which Debian ships apart from the compiler.
if command -v clang++-14 >/dev/null 2>&1; then packages+=(libclang-rt-14-dev); fi

exec "$(dirname "${BASH_SOURCE[0]}")/apt-install.sh" "${packages[@]}"
