#!/usr/bin/env bash
# The README's first command: install what is needed, build in Release, and run the main job on
# the data that ships in samples/: a bracket of seven 8-bit photographs of a chrome ball (a
# simulated camera photographing a mirror ball made from a CC0 probe: samples/README.md) is
# assembled into a radiance map, converted from the mirror ball into an RGBA16F KTX2 cube map
# with mips, and rendered headless (EGL, no display needed) lighting a glass sphere and a
# dispersive torus; `probe info` describes each file on the way.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build/release"
"$root/scripts/build.sh" "$build"

probe="$build/bin/probe"
out="$root/out/demo"
mkdir -p "$out"
bracket="$root/samples/brackets/chrome-ball"
echo
echo "== probe info: the first and last photograph of the bracket"
"$probe" info "$bracket/0.png" "$bracket/6.png"
echo
echo "== probe assemble: seven exposures of the chrome ball into one radiance map"
echo "   (32-bit float: radiance per second of a 1/100000 s exposure exceeds half floats at the sun)"
"$probe" assemble --list "$bracket/exposures.txt" -o "$out/chrome-ball.exr" --float \
  --save-response "$out/response.csv" --plot-response "$out/response.svg"
"$probe" info "$out/chrome-ball.exr"
echo
echo "== probe convert: the mirror ball into a KTX2 cube map with mips, and a lat-long to look at"
# The sample's ball is a virtual, ideal mirror (no steel reflectance to divide out, seen from
# afar): a photographed steel ball takes the default --ball-reflectance 0.6 (and --ball-distance).
"$probe" convert "$out/chrome-ball.exr" --from mirrorball --ball-reflectance 1 -o "$out/chrome-ball.ktx2" --mips
"$probe" convert "$out/chrome-ball.ktx2" --to latlong -o "$out/chrome-ball-latlong.exr"
"$probe" info "$out/chrome-ball.ktx2"
echo
echo "== probe render: the cube map lighting objects, headless"
"$probe" render "$out/chrome-ball.ktx2" -o "$out/preview.png" --material fresnel --camera 20,8,3.2
"$probe" render "$out/chrome-ball.ktx2" -o "$out/preview-split.png" --mesh torus --material dispersion \
  --split 0.5 --camera -35,25,3
"$probe" render "$out/chrome-ball.ktx2" -o "$out/preview.exr" --material reflect --camera 20,8,3.2
echo
echo "== image-based lighting: the GGX chain, SH and DFG table, and the pbr materials lit by them"
"$probe" prefilter "$out/chrome-ball.ktx2" -o "$out/specular.ktx2"
"$probe" sh "$out/chrome-ball.ktx2"
"$probe" render "$out/chrome-ball.ktx2" -o "$out/preview-pbr.png" --mesh torus --material pbr \
  --roughness 0.35 --metallic 1 --color 1,0.78,0.34 --camera 20,25,3.2
"$probe" render "$out/chrome-ball.ktx2" -o "$out/preview-chrome-grey.png" --material chrome-grey \
  --camera 20,8,2.6
echo "== the lens effects (off by default): streaks and lens flare from the bright pass, on the"
echo "   sunset probe that ships in samples/ (its sun, refracted by the glass, and seen directly)"
"$probe" render "$root/samples/probes/sunset.exr" -o "$out/preview-streaks.png" --material fresnel \
  --camera -30,5,3.2 --threshold 20 --bloom 0.02 --streaks 0.3 --streak-count 6
"$probe" render "$root/samples/probes/sunset.exr" -o "$out/preview-flare.png" --material fresnel \
  --camera -7,3,3.2 --threshold 20 --bloom 0.02 --flare 0.5 --flare-ghosts 5
echo "== depth of field (off by default): f/2.8 focused on the glass sphere's front"
"$probe" render "$root/samples/probes/sunset.exr" -o "$out/preview-dof.png" --material fresnel \
  --camera -7,3,3.2 --threshold 20 --bloom 0.02 --aperture 2.8 --focus 2.2
echo
echo "== two views of a chrome ball, cropped by hand: simulated, assembled, merged into one lat-long"
# The studio probe photographed as a steel ball (reflectance 0.6) 5 diameters away with an 85 mm
# lens, twice: the second time the camera has walked 90 degrees round the ball, and is held 3
# degrees higher and tilted 2 degrees (the merge finds that turn from the images). Three exposures
# each, the ball jittering between frames, every frame cropped round the ball by hand (so the
# frames differ in size) in front of a cluttered background. Each bracket is assembled with
# --ball (the ball found in every frame), and the two are merged with --views: each direction
# from the view that sees it best, the photographer in each view (the camera at the centre, the
# body below it) taken from the other.
turned="$out/studio-turned.exr"
"$probe" convert "$root/samples/probes/studio.exr" --rotate 90,3,-2 --to latlong -o "$turned" -q
for v in 1 2; do
  if [ "$v" = 1 ]; then src="$root/samples/probes/studio.exr"; seed=4; else src="$turned"; seed=14; fi
  "$probe" simulate "$src" --chrome-ball --size 900x600 --distance 5 --focal 85 \
    --background "$root/samples/probes/sunset.exr" --clutter 40 --hand-crop 12 --jitter 4 \
    --stops=-4,-2,0 --seed "$seed" -o "$out/ball-view$v"
  "$probe" assemble --list "$out/ball-view$v/exposures.txt" --ball -o "$out/ball-view$v.exr"
done
"$probe" convert "$out/ball-view1.exr" "$out/ball-view2.exr" --views 0,90 --ball-distance 5 \
  -o "$out/two-views-latlong.exr"

echo
echo "Outputs are in $out:"
echo "  chrome-ball.exr (radiance map), chrome-ball.ktx2 (cube map), chrome-ball-latlong.exr,"
echo "  two-views-latlong.exr (two hand-cropped ball brackets merged),"
echo "  preview.png, preview-split.png (HDR left, LDR right), preview.exr (linear HDR),"
echo "  specular.ktx2 (GGX-prefiltered chain), preview-pbr.png, preview-chrome-grey.png,"
echo "  preview-streaks.png, preview-flare.png, preview-dof.png (the lens effects)."
echo "The probe command is $probe; look around with: $probe preview $out/chrome-ball.ktx2"
