#!/usr/bin/env bash
# Installs the peer programs the benchmarks run beside probe (never dependencies of probe):
# Luminance HDR's command line (luminance-hdr: its anti-ghosting) and Hugin's align_image_stack
# (hugin-tools: registration of hand-held brackets). Idempotent, as scripts/install-deps.sh.
set -euo pipefail

packages=(luminance-hdr hugin-tools)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO=sudo; else
    echo "bench-peers: need root to install: ${missing[*]}" >&2
    exit 1
  fi
else
  SUDO=
fi
echo "bench-peers: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
