#!/usr/bin/env bash
# Configures and builds probe: scripts/build.sh BUILD_DIR [extra CMake arguments...]
# Installs the Debian packages first (scripts/install-deps.sh; a no-op when they are there).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build/release}"
shift || true

"$root/scripts/install-deps.sh"

generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
# A build folder configured with another generator cannot be reused: start it afresh.
if [ -f "$build/CMakeCache.txt" ] && ! grep -q "CMAKE_GENERATOR:INTERNAL=${generator[1]:-Unix Makefiles}" "$build/CMakeCache.txt"; then
  rm -rf "$build"
fi
cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release -DPROBE_WERROR=ON "$@"
cmake --build "$build" --parallel "$(nproc)"
