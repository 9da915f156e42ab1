#version 330 core
// Bloom's bright pass at full resolution: only what lies above the threshold, hue kept.
#include "lib/bloom.glsl"
out vec4 color;
uniform sampler2D scene;
uniform float threshold;
void main() {
  color = vec4(brightPass(texelFetch(scene, ivec2(gl_FragCoord.xy), 0).rgb, threshold), 1.0);
}
