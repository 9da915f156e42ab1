#version 330 core
// The streaks' and flare's own image of bloom's bright pass, at a quarter of the screen's size:
// see lib/lens.glsl and probe/display/lens.h (lensDownsample).
#include "lib/lens.glsl"
in vec2 uv;
out vec4 color;
uniform sampler2D source;
uniform vec2 sourceTexel;  // 1 / source size
uniform vec2 scale;        // source size / destination size
void main() {
  color = vec4(lensDownsample(source, uv, sourceTexel, scale), 1.0);
}
