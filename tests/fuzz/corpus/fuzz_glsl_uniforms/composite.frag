#version 330 core
// The display pass: scene + bloom, exposure (manual, plus eye adaptation when on), then a tone
// map and sRGB encoding, or OpenColorIO's display/view transform, or the linear HDR values.
// Left of the divider the HDR pipeline; right of it the LDR scene (8-bit probe, 8-bit buffer).
#include "lib/bloom.glsl"
#include "lib/tonemap.glsl"
// OpenColorIO's generated OCIODisplay() when PROBE_OCIO is defined; an empty file otherwise
// (the renderer supplies it: #include is expanded before the preprocessor sees #ifdef).
#include "ocio.glsl"
// Variants are compiled per setting (the renderer defines these), so that a software rasteriser,
// which runs every side of a branch, pays only for the operator and bloom in use.
#ifndef PROBE_BLOOM
#define PROBE_BLOOM 1
#endif
#ifndef PROBE_DOF
#define PROBE_DOF 0
#endif
#ifndef PROBE_LENS
#define PROBE_LENS 1
#endif
// PROBE_SIDE 1: the split screen's LDR side (drawn right of the divider, under a scissor);
// otherwise the HDR side, or the whole screen without a split.
#ifndef PROBE_SIDE
#define PROBE_SIDE 0
#endif
#ifndef PROBE_TONEMAP
#define PROBE_TONEMAP toneMap
#endif
#ifndef PROBE_LINEAR_OUTPUT
#define PROBE_LINEAR_OUTPUT (linearOutput != 0)
#endif
in vec2 uv;
out vec4 color;
uniform sampler2D sceneHdr;
uniform sampler2D sceneLdr;
uniform sampler2D bloomLevel1;
uniform sampler2D adaptedExposure;
uniform float bloomWeight;     // intensity / number of levels (0: bloom off)
uniform sampler2D dofBlurred;   // depth of field's far and near fields, premultiplied (display/depth_of_field.h)
uniform sampler2D lensImage;   // streaks and lens flare at their reduced size, times their intensities
uniform int autoExposure;
uniform float exposureStops;
uniform int toneMap;
uniform float maxBrightness;
uniform float whitePoint;
uniform float ldrScale;        // undoes the exposure the 8-bit probe was made with
uniform float splitX;          // the divider in pixels; negative: no split
uniform int linearOutput;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  vec3 c;
#if PROBE_SIDE == 1
  c = texelFetch(sceneLdr, p, 0).rgb * ldrScale;
#else
  {
    c = texelFetch(sceneHdr, p, 0).rgb;
#if PROBE_DOF
    // The blurred fields, premultiplied (none in focus).
    vec4 blurred = texture(dofBlurred, uv);
    c = c * (1.0 - blurred.a) + blurred.rgb;
#endif
#if PROBE_BLOOM
    // One bilinear tap of level 1 (probe::display::computeBloom's last step).
    c += bloomWeight * texture(bloomLevel1, uv).rgb;
#endif
#if PROBE_LENS
    // One bilinear tap (probe::display::magnify) of both (display/lens.h).
    c += texture(lensImage, uv).rgb;
#endif
  }
#endif
  float stops = exposureStops;
  if (autoExposure != 0) stops += texelFetch(adaptedExposure, ivec2(0), 0).r;
  vec3 outColor;
  if (PROBE_LINEAR_OUTPUT) {
    outColor = c * exp2(stops);
  } else {
#ifdef PROBE_OCIO
    outColor = OCIODisplay(vec4(c * exp2(stops), 1.0)).rgb;
#else
    outColor = displayEncode(applyToneMap(PROBE_TONEMAP, c, stops, maxBrightness, whitePoint));
#endif
    if (splitX >= 0.0 && abs(gl_FragCoord.x - splitX) < 1.0) outColor = vec3(1.0);
  }
  color = vec4(outColor, 1.0);
}
