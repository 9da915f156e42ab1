#version 330 core
// Auto-exposure, step 1: the log of scene luminance on a small power-of-two grid whose mip chain
// then averages it; four bilinear taps per texel (16 scene pixels) so that a small bright
// source is not skipped.
#include "lib/color.glsl"
in vec2 uv;
out vec4 color;
uniform sampler2D scene;
uniform vec2 cell;     // one grid texel, in scene texture coordinates
uniform vec2 uvScale;  // the part of the scene the grid spans (the HDR side of a split)
const float kEpsilon = 1e-4;
void main() {
  float sum = 0.0;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      vec3 c = texture(scene, uv * uvScale + (vec2(i, j) - 0.5) * 0.5 * cell).rgb;
      float l = luminance(c);
      sum += log(kEpsilon + ((l > 0.0 && !isinf(l)) ? l : 0.0));
    }
  color = vec4(sum * 0.25, 0.0, 0.0, 1.0);
}
