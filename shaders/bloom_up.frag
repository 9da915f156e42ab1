#version 330 core
// One step up the bloom chain: a 3x3 tent of the coarser level, added (by blending) to this one.
#include "lib/bloom.glsl"
in vec2 uv;
out vec4 color;
uniform sampler2D coarse;
uniform vec2 radius;  // one texel of this level, in texture coordinates
void main() {
  color = vec4(bloomUpsampleTent(coarse, uv, radius), 1.0);
}
