#version 330 core
// Pseudo lens flare (Chapman): ghosts mirrored through the centre and a halo, from the effects'
// eighth-resolution image of the bright pass. See lib/lens.glsl and probe/display/lens.h.
#include "lib/lens.glsl"
in vec2 uv;
out vec4 color;
uniform sampler2D source;
uniform vec2 sourceTexel;
uniform int ghosts;
uniform float dispersal;
uniform float haloWidth;
uniform float chromatic;
uniform float aspect;
uniform float weight;  // the flare's intensity: added (blended) into the lens image
void main() {
  color = vec4(weight * lensFlare(source, uv, sourceTexel, ghosts, dispersal, haloWidth, chromatic, aspect), 1.0);
}
