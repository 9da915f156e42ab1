#!/usr/bin/env bash
# The README's first command: install what is needed, build in Release, and run the main job
# on the data that ships in samples/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build/release"
"$root/scripts/build.sh" "$build"

probe="$build/bin/probe"
echo
echo "== probe info samples/probes/*.exr"
"$probe" info "$root"/samples/probes/*.exr
echo
echo "The probe command is $probe (probe --help lists its subcommands)."
