#version 330 core
// Auto-exposure, step 2: the exposure the average asks for, approached exponentially over time
// (eye adaptation). The result lives in a 1x1 texture, so nothing is read back to the CPU.
#include "lib/eye_adaptation.glsl"
out vec4 color;
uniform sampler2D logLuminance;  // mip level `topLevel` is 1x1: the mean of the logs
uniform float topLevel;
uniform sampler2D previous;      // 1x1: last frame's exposure in stops
uniform float dt;                // seconds since the last frame; < 0 resets
uniform float tau;
uniform float key;
uniform float minStops;
uniform float maxStops;
void main() {
  float logAverage = textureLod(logLuminance, vec2(0.5), topLevel).r;
  float target = clamp(autoExposureStops(logAverage, key, 0.0), minStops, maxStops);
  float current = texelFetch(previous, ivec2(0), 0).r;
  color = vec4(dt < 0.0 ? target : adaptStops(current, target, dt, tau), 0.0, 0.0, 1.0);
}
