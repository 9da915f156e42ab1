#!/usr/bin/env bash
# Regenerates the seed corpora in tests/fuzz/corpus/<target>/ (committed; rerun only to change
# them): tiny images from oiiotool (openimageio-tools), KTX2 files from probe's own writer,
# the binary layouts the harnesses read (see the comment at the top of each fuzz_*.cpp), and
# the hostile files from ../shared/data/fuzz/. Files named regress-* are crash reproducers saved
# from fuzzing runs, and files named libpng-* are PNGs made chunk by chunk (the direct libpng
# reader's variants, and the ones it leaves to OpenImageIO: palette, interlaced, eXIf): this
# script leaves both alone.
#   tests/fuzz/make_corpus.sh [path/to/probe]    (default build/release/bin/probe)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
probe="${1:-$root/build/release/bin/probe}"
shared="$root/../shared/data/fuzz"
c="$here/corpus"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

for t in fuzz_image_exr fuzz_image_hdr fuzz_image_png fuzz_image_jpg fuzz_image_tif fuzz_ktx2 \
         fuzz_cube_faces fuzz_bracket fuzz_exposure_list fuzz_response_csv fuzz_number_list \
         fuzz_parse_size fuzz_byte_size fuzz_detect fuzz_convert fuzz_transfer_spec fuzz_ball_attribute; do
  mkdir -p "$c/$t"
  find "$c/$t" -type f ! -name 'regress-*' ! -name 'libpng-*' -delete
done

# A small HDR gradient (values 0.01 .. 40) to derive the image seeds from.
oiiotool --pattern fill:topleft=0.01,0.02,0.03:topright=1,0.5,0.25:bottomleft=4,8,2:bottomright=40,20,10 8x4 3 \
  -d float -o "$tmp/grad.exr"
src="$tmp/grad.exr"

# OpenEXR: pixel types, channel counts, compressions, tiles.
e="$c/fuzz_image_exr"
for comp in none rle zips zip piz pxr24 b44 dwab; do
  oiiotool "$src" -d half --compression "$comp" -o "$e/rgb_half_$comp.exr"
done
oiiotool "$src" -d float --compression zip -o "$e/rgb_float.exr"
oiiotool "$src" --ch R -d half -o "$e/y_half.exr"
oiiotool "$src" --ch R,G,B,A=1.0 -d half -o "$e/rgba_half.exr"
oiiotool "$src" -d half --tile 4 4 -o "$e/rgb_tiled.exr"
oiiotool "$src" --origin +3+5 -d half -o "$e/rgb_origin.exr"
oiiotool "$src" --attrib envmap latlong -d half -o "$e/latlong_attr.exr"

# Radiance RGBE: flat (width < 8) and run-length encoded (width >= 8).
h="$c/fuzz_image_hdr"
oiiotool "$src" -o "$h/rgb_8x4.hdr"
oiiotool "$src" --resize 4x2 -o "$h/rgb_4x2.hdr"
oiiotool "$src" --resize 16x8 -o "$h/rgb_16x8.hdr"

# PNG, JPEG, TIFF: 8 and 16 bit, grey and colour, alpha, compressions, tiles, float TIFF.
oiiotool "$src" --mulc 0.02 -d uint8 -o "$tmp/ldr8.png"
ldr="$tmp/ldr8.png"
p="$c/fuzz_image_png"
oiiotool "$ldr" -d uint8 -o "$p/rgb8.png"
oiiotool "$ldr" -d uint16 -o "$p/rgb16.png"
oiiotool "$ldr" --ch R -d uint8 -o "$p/grey8.png"
oiiotool "$ldr" --ch R,G,B,A=0.5 -d uint16 -o "$p/rgba16.png"
oiiotool "$ldr" --ch R,A=1.0 -d uint8 -o "$p/greya8.png"
j="$c/fuzz_image_jpg"
oiiotool "$ldr" -d uint8 -o "$j/rgb.jpg"
oiiotool "$ldr" --ch R -d uint8 -o "$j/grey.jpg"
oiiotool "$ldr" -d uint8 --attrib Exif:ExposureTime 0.004 --attrib Exif:FNumber 8 \
  --attrib Exif:PhotographicSensitivity 100 -o "$j/exif.jpg"
t="$c/fuzz_image_tif"
oiiotool "$ldr" -d uint8 -o "$t/rgb8.tif"
oiiotool "$ldr" -d uint16 --compression lzw -o "$t/rgb16_lzw.tif"
oiiotool "$ldr" --ch R -d uint16 --compression zip -o "$t/grey16_zip.tif"
oiiotool "$src" -d float -o "$t/rgb_float.tif"
oiiotool "$src" -d half -o "$t/rgb_half.tif"
oiiotool "$ldr" -d uint8 --tile 16 16 -o "$t/rgb8_tiled.tif"
oiiotool "$ldr" -d uint8 --compression packbits -o "$t/rgb8_packbits.tif"

# Hostile headers (huge claims, no data; a huge data-window origin).
cp "$shared/hdr_16k.hdr" "$h/shared-hdr_16k.hdr"
cp "$shared/png_16k_rgba8.png" "$shared/png_16k_rgba16.png" "$p/"
for f in "$p"/png_16k_*.png; do mv "$f" "$p/shared-$(basename "$f")"; done
for f in exr_16k_4ch.exr exr_16k_64ch.exr exr_large_origin.exr; do cp "$shared/$f" "$e/shared-$f"; done
chmod u+w "$c"/*/shared-*

# KTX2 from probe's own writer: half and float, with and without mips.
k="$c/fuzz_ktx2"
oiiotool "$src" --resize 16x8 -d half -o "$tmp/ll.exr"
"$probe" convert -q "$tmp/ll.exr" --from latlong -o "$k/half_2.ktx2" --size 2
"$probe" convert -q "$tmp/ll.exr" --from latlong -o "$k/float_2.ktx2" --size 2 --float
"$probe" convert -q "$tmp/ll.exr" --from latlong -o "$k/half_4_mips.ktx2" --size 4 --mips
"$probe" prefilter -q "$tmp/ll.exr" --from latlong -o "$k/prefiltered_4.ktx2" --size 4  # key/value data
"$probe" dfg -q -o "$k/dfg_table_4.ktx2" --size 4 --samples 16                        # an RG 2-D table

# Little-endian 16-bit length, then the file's bytes.
le16() { local n; n=$(stat -c %s "$1"); printf "\\x$(printf %02x $((n & 255)))\\x$(printf %02x $((n >> 8)))"; }
chunk() { le16 "$1"; cat "$1"; }

# Cube faces: extension byte (0 exr, 1 hdr, 2 png, 3 tif), then up to six faces.
oiiotool "$src" --resize 4x4 -d half -o "$tmp/face.exr"
oiiotool "$src" --resize 4x4 -o "$tmp/face.hdr"
oiiotool "$ldr" --resize 4x4 -d uint8 -o "$tmp/face.png"
oiiotool "$ldr" --resize 2x2 -d uint8 -o "$tmp/face2.png"
f="$c/fuzz_cube_faces"
{ printf '\x00'; chunk "$tmp/face.exr"; } >"$f/exr_same.bin"
{ printf '\x01'; chunk "$tmp/face.hdr"; } >"$f/hdr_same.bin"
{ printf '\x02'; chunk "$tmp/face.png"; } >"$f/png_same.bin"
{ printf '\x02'; for i in 1 2 3 4 5; do chunk "$tmp/face.png"; done; chunk "$tmp/face2.png"; } >"$f/png_mismatch.bin"

# Brackets: frame count byte (0: 2), container byte (0 png, 1 tif), per frame width, height,
# channels, flags (1: 16-bit, 2: no ExposureTime, 4: FNumber, 8: ISO) and three floats (time,
# f-number, ISO), then the codes' length (u16), the codes and the list (fuzz_bracket.cpp).
b="$c/fuzz_bracket"
printf '\x00\x00\x08\x04\x03\x00\x6f\x12\x83\x3b\x00\x00\x00\x41\x00\x00\xc8\x42\x08\x04\x03\x00\x00\x00\x80\x3d\x00\x00\x00\x41\x00\x00\xc8\x42\x08\x00\x0a\x28\x5a\xa0\xdc\xfa\x1e\x78img0.png 1/250\nimg1.png 1/16  # bright\n' >"$b/png2_list.bin"
printf '\x01\x01\x08\x04\x03\x0d\x6f\x12\x83\x3b\x33\x33\xb3\x40\x00\x00\x48\x43\x08\x04\x03\x0d\x6f\x12\x83\x3c\x33\x33\xb3\x40\x00\x00\x48\x43\x08\x04\x03\x0d\x00\x00\x80\x3d\x33\x33\xb3\x40\x00\x00\x48\x43\x08\x00\x0a\x28\x5a\xa0\xdc\xfa\x1e\x78img0.tif 0.004\nimg1.tif 0.016\nimg2.tif 1/16\n' >"$b/tif3_exif16.bin"
printf '\x00\x00\x08\x04\x03\x00\x6f\x12\x83\x3b\x00\x00\x00\x41\x00\x00\xc8\x42\x04\x04\x01\x03\x00\x00\x00\x00\x00\x00\x00\x41\x00\x00\xc8\x42\x08\x00\x0a\x28\x5a\xa0\xdc\xfa\x1e\x78img0.png 1/250\nimg1.png 1/250\n' >"$b/mismatch.bin"

# Exposure lists.
x="$c/fuzz_exposure_list"
printf 'img0.png 1/250\nimg1.png 1/60\n' >"$x/simple.txt"
printf '# comment\n\nmy file.png\t0.5\r\nb.png 2 # two\nc.png 1/3.2\n' >"$x/spaces_crlf.txt"
printf 'a.png 1e-3\nb.png 30\n' >"$x/exponent.txt"
head -c 2048 "$root/../shared/data/memorial/exposures.txt" >"$x/memorial.txt"

# Response curves: 8-bit, one and three channels.
r="$c/fuzz_response_csv"
{ echo 'z,g'; for z in $(seq 0 255); do echo "$z,$(( z - 128 ))e-2"; done; } >"$r/grey8.csv"
{ echo 'z,r,g,b'; for z in $(seq 0 255); do v=$(( z - 128 )); echo "$z,${v}e-2,${v}.5e-2,-${z}e-9"; done; } | sed 's/--/-/g' >"$r/rgb8.csv"
printf 'z,r\r\n0,1\r\n' >"$r/short_crlf.csv"

# Number lists: count byte (0 any, else exactly that many), then the text.
n="$c/fuzz_number_list"
printf '\x03-2,0,2' >"$n/stops.txt"
printf '\x0390,0,0' >"$n/rotate.txt"
printf '\x00450.5,450,4.4e2' >"$n/ball.txt"
printf '\x001/4,inf,nan,0x1p3' >"$n/odd.txt"
printf '\x02,' >"$n/empty_items.txt"

# The probe:ball attribute: cx,cy,r as probe assemble --ball writes it, spaces, and near misses.
b="$c/fuzz_ball_attribute"
printf '117.5,117.5,117.5' >"$b/written.txt"
printf ' 240.25 , 236.5,231.125 ' >"$b/spaces.txt"
printf '1e308,-1e308,4.9e-324' >"$b/extremes.txt"
printf '1,2,0' >"$b/zero_radius.txt"
printf '1,2' >"$b/short.txt"
printf '1,2,3,' >"$b/trailing.txt"

t="$c/fuzz_transfer_spec"
printf '\x00srgb' >"$t/srgb.txt"
printf '\x00linear' >"$t/linear.txt"
printf '\x00gamma:2.2' >"$t/gamma.txt"
printf '\x00gamma:1e-300' >"$t/gamma_tiny.txt"
printf '\x00r.csv' >"$t/response.txt"
printf '\x01Gamma2.2' >"$t/attr_gamma.txt"
printf '\x01Linear' >"$t/attr_linear.txt"
printf '\x01sRGB' >"$t/attr_srgb.txt"

s="$c/fuzz_parse_size"
printf '1280x720' >"$s/hd.txt"
printf '16384x1' >"$s/max.txt"
printf ' 12x+34' >"$s/signs.txt"
printf '1x1x' >"$s/tail.txt"

m="$c/fuzz_byte_size"
printf '4G' >"$m/giga.txt"
printf '1.5GiB' >"$m/fraction_gib.txt"
printf '512mb' >"$m/lower_mb.txt"
printf '2000000000' >"$m/plain.txt"
printf '0x10K' >"$m/hex.txt"
printf '1e30T' >"$m/overflow.txt"
printf -- '-1M' >"$m/negative.txt"

# Detection: width byte, shape byte (0 free, 1 2:1, 2 3:4, 3 4:3, 4 1:6, 5 6:1, 6 1:1), height
# byte, channel byte (0..3 -> 1..4), then floats.
one='\x00\x00\x80\x3f'; half='\x00\x00\x00\x3f'; four='\x00\x00\x80\x40'; hundred='\x00\x00\xc8\x42'
zero='\x00\x00\x00\x00'; neg='\x00\x00\x80\xbf'; nan='\x00\x00\xc0\x7f'; inf='\x00\x00\x80\x7f'
huge='\xe6\xb1\x61\x7f'; tiny='\x60\x42\xa2\x0d'
d="$c/fuzz_detect"
printf "\\x20\\x01\\x00\\x02$one$half$four$hundred$zero$one" >"$d/latlong.bin"
printf "\\x03\\x02\\x00\\x00$zero$one$zero$zero$zero$zero$one$one$one$zero$one$zero" >"$d/vcross.bin"
printf "\\x10\\x06\\x00\\x02$zero$zero$one$four$hundred$four$one$zero$zero" >"$d/disc.bin"
printf "\\x06\\x04\\x00\\x03$one$nan$inf$neg$huge$tiny" >"$d/cube_invalid.bin"
printf "\\x0c\\x05\\x00\\x00$half$four" >"$d/hstrip.bin"
printf "\\x07\\x00\\x05\\x01$one$hundred" >"$d/free.bin"

# Resampler: source, size, second size, channels, target, target face, flags [rotation]
# [disc], floats. Flags: 1 cube output, 2 no filter, 4 OpenEXR lat-long, 8 rotation, 16 disc.
v="$c/fuzz_convert"
px="$one$half$four$hundred$zero$one$tiny$four"
printf "\\x00\\x07\\x00\\x02\\x03\\x08\\x00$px" >"$v/latlong_to_vcross.bin"
printf "\\x00\\x03\\x00\\x03\\x00\\x04\\x05$px" >"$v/latlong_to_cube_nofilter.bin"
printf "\\x00\\x03\\x00\\x02\\x00\\x04\\x04$px" >"$v/exr_latlong.bin"
printf "\\x01\\x0f\\x00\\x02\\x00\\x10\\x08\\x1e\\x0a\\xfb$px" >"$v/angular_rotated.bin"
printf "\\x02\\x0f\\x0b\\x03\\x01\\x06\\x10\\x00\\x00\\x00\\x00\\x00\\x00\\x20\\x40\\x00\\x00\\x00\\x00\\x00\\x00\\x20\\x40\\x00\\x00\\x00\\x00\\x00\\x00\\x10\\x40$px" >"$v/mirrorball_disc.bin"
printf "\\x03\\x01\\x00\\x02\\x06\\x03\\x00$px" >"$v/vcross_to_hstrip.bin"
printf "\\x04\\x02\\x00\\x03\\x02\\x08\\x21$px" >"$v/hcross_to_mirrorball.bin"
printf "\\x05\\x01\\x00\\x01\\x04\\x04\\x00$px" >"$v/cube_to_hcross.bin"
printf "\\x06\\x02\\x00\\x02\\x00\\x08\\x00$px" >"$v/hstrip_to_latlong.bin"
printf "\\x07\\x03\\x00\\x03\\x00\\x08\\x00$px" >"$v/cubemap_to_latlong.bin"
printf "\\x07\\x03\\x00\\x03\\x03\\x04\\x01$px" >"$v/cubemap_exact.bin"
printf "\\x07\\x03\\x00\\x00\\x00\\x08\\x00$px" >"$v/cubemap_1ch_to_latlong.bin"
printf "\\x07\\x05\\x00\\x01\\x03\\x04\\x01$px" >"$v/cubemap_2ch_to_faces.bin"
printf "\\x02\\x0f\\x0f\\x02\\x00\\x08\\x10\\xea\\x8c\\xa0\\x39\\x59\\x3e\\x29\\x46\\x00\\x00\\x00\\x00\\x00\\x00\\x20\\x40\\x1d\\x4a\\x9c\\xf4\\x87\\x82\\x07\\x48$px" >"$v/mirrorball_huge_disc.bin"
printf "\\x00\\x07\\x00\\x02\\x01\\x10\\x00$one$nan$inf$neg$huge$tiny\\x00\\x00\\x80\\xff" >"$v/latlong_invalid.bin"

du -sh "$c"
