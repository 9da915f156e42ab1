#!/usr/bin/env bash
# Regenerates samples/brackets/chrome-ball/: a SIMULATED bracket of photographs of a chrome ball,
# made from samples/probes/sunset.exr with probe's own tools, byte for byte the same every run.
#   samples/make-chrome-ball.sh [PROBE [CRF_FOLDER]]
# PROBE defaults to build/release/bin/probe; CRF_FOLDER (the DoRF response database, only needed
# to generate, not to use, the bracket) to ../shared/data/crf beside the checkout.
#
# The virtual ball: the lat-long probe resampled into a 256 x 256 mirror-ball image (what a
# perfect chrome sphere shows to a distant orthographic camera). The virtual camera: DoRF curve
# 50 (a real measured response, one the assembly tests also use), noise of 0.5 code levels,
# 8-bit PNG, seven exposures two stops apart from -10 to +2 around "median at mid grey":
# the sun (red channel about 10 stops over the median) peaks at code ~248 in the darkest frame,
# and the 0.1% darkest pixels sit some ten noise sigmas above black in the brightest.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
probe="${1:-$root/build/release/bin/probe}"
crf="${2:-$root/../shared/data/crf}"
out="$root/samples/brackets/chrome-ball"

[ -x "$probe" ] || { echo "make-chrome-ball.sh: no probe binary at $probe" >&2; exit 1; }
[ -f "$crf/dorf_brightness.txt" ] || { echo "make-chrome-ball.sh: no DoRF data in $crf" >&2; exit 1; }

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

"$probe" convert "$root/samples/probes/sunset.exr" --to mirrorball --size 256 \
  -o "$work/ball.exr" -q
"$probe" simulate "$work/ball.exr" --response dorf:50 --crf "$crf" \
  --stops=-10,-8,-6,-4,-2,0,2 --noise 0.5 --bits 8 --seed 1 -o "$work/bracket"

# Replace the folder's contents only once everything was written.
mkdir -p "$out"
rm -f "$out"/*.png "$out/exposures.txt"
cp "$work"/bracket/*.png "$work/bracket/exposures.txt" "$out/"
ls -l "$out"
