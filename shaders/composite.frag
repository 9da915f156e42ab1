#version 330 core
// The display pass: scene + bloom, exposure (manual, plus eye adaptation when on), then a tone
// map and sRGB encoding, or OpenColorIO's display/view transform, or the linear HDR values.
// Left of the divider the HDR pipeline; right of it the LDR scene (8-bit probe, 8-bit buffer).
#include "lib/bloom.glsl"
#include "lib/tonemap.glsl"
// OpenColorIO's generated OCIODisplay() when PROBE_OCIO is defined; an empty file otherwise
// (the renderer supplies it: #include is expanded before the preprocessor sees #ifdef).
#include "ocio.glsl"
in vec2 uv;
out vec4 color;
uniform sampler2D sceneHdr;
uniform sampler2D sceneLdr;
uniform sampler2D bloomLevel1;
uniform sampler2D adaptedExposure;
uniform vec2 bloomRadius;      // one full-resolution texel in texture coordinates
uniform float bloomWeight;     // intensity / number of levels (0: bloom off)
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
  bool ldr = splitX >= 0.0 && gl_FragCoord.x >= splitX;
  vec3 c;
  if (ldr) {
    c = texelFetch(sceneLdr, p, 0).rgb * ldrScale;
  } else {
    c = texelFetch(sceneHdr, p, 0).rgb;
    if (bloomWeight > 0.0) c += bloomWeight * bloomUpsampleTent(bloomLevel1, uv, bloomRadius);
  }
  float stops = exposureStops;
  if (autoExposure != 0) stops += texelFetch(adaptedExposure, ivec2(0), 0).r;
  vec3 outColor;
  if (linearOutput != 0) {
    outColor = c * exp2(stops);
  } else {
#ifdef PROBE_OCIO
    outColor = OCIODisplay(vec4(c * exp2(stops), 1.0)).rgb;
#else
    outColor = displayEncode(applyToneMap(toneMap, c, stops, maxBrightness, whitePoint));
#endif
    if (splitX >= 0.0 && abs(gl_FragCoord.x - splitX) < 1.0) outColor = vec3(1.0);
  }
  color = vec4(outColor, 1.0);
}
