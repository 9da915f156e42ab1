#version 330 core
// One step down the bloom chain: the 13-tap filter of Jimenez (Call of Duty: Advanced Warfare,
// SIGGRAPH 2014), a weighted sum of five 4x4 boxes that conserves energy wherever a bright texel
// lies, so a moving sun does not flicker.
#include "lib/bloom.glsl"
in vec2 uv;
out vec4 color;
uniform sampler2D source;
uniform vec2 sourceTexel;  // 1 / source size
void main() {
  color = vec4(bloomDownsample13(source, uv, sourceTexel), 1.0);
}
