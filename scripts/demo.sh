#!/usr/bin/env bash
# The README's first command: install what is needed, build in Release, and run the main job
# on the data that ships in samples/: photograph a sample probe with a simulated camera (a real
# DoRF-like response is not shipped, so a gamma 2.2 camera with noise), assemble the bracket back
# into a radiance map, convert it into a vertical cross and an RGBA16F KTX2 cube map, and
# describe them.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build/release"
"$root/scripts/build.sh" "$build"

probe="$build/bin/probe"
out="$root/out/demo"
mkdir -p "$out"
echo
echo "== probe info samples/probes/*.exr"
"$probe" info "$root"/samples/probes/*.exr
echo
echo "== probe simulate: a 5-exposure bracket of samples/probes/sunset.exr"
"$probe" simulate "$root/samples/probes/sunset.exr" --response gamma:2.2 \
  --stops -4,-2,0,2,4 --noise 1 --seed 1 -o "$out/bracket"
echo
echo "== probe assemble: the bracket back into a radiance map"
"$probe" assemble --list "$out/bracket/exposures.txt" -o "$out/sunset-assembled.exr" \
  --save-response "$out/response.csv" --plot-response "$out/response.svg"
echo
"$probe" info "$out/sunset-assembled.exr"
echo
echo "== probe convert: the radiance map into a vertical cross and a KTX2 cube map with mips"
"$probe" convert "$out/sunset-assembled.exr" --to vcross -o "$out/sunset-vcross.exr"
"$probe" convert "$out/sunset-assembled.exr" -o "$out/sunset.ktx2" --mips
echo
"$probe" info "$out/sunset-vcross.exr" "$out/sunset.ktx2"
echo
echo "Outputs are in $out; the probe command is $probe (probe --help lists its subcommands)."
