#version 330 core
// One pass of one streak direction (Kawase): see lib/lens.glsl and probe/display/lens.h. The
// last pass of each direction is blended (added) into the lens image with weight intensity / count.
#include "lib/lens.glsl"
in vec2 uv;
out vec4 color;
uniform sampler2D source;
uniform vec2 sourceTexel;  // 1 / source size (the same size as the target)
uniform vec2 direction;
uniform float step;        // 4^pass
uniform vec4 weights;      // the pass's four tap weights, normalised
uniform float weight;      // 1, or intensity / count on a direction's last pass
void main() {
  color = vec4(weight * streakPass(source, uv, sourceTexel, direction, step, weights), 1.0);
}
