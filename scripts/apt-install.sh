#!/usr/bin/env bash
# apt-install.sh PACKAGE...: installs the Debian packages that are not installed yet, as root
# (or through sudo), and touches nothing when all are. Shared by install-deps.sh and
# bench-peers.sh.
set -euo pipefail
missing=()
for p in "$@"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO=sudo; else
    echo "$(basename "$0"): need root to install: ${missing[*]}" >&2
    exit 1
  fi
else
  SUDO=
fi

echo "installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
