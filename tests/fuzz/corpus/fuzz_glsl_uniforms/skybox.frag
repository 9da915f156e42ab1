#version 330 core
// The environment seen directly: the world direction through each pixel, from the inverse of
// the projection times the view's rotation (per fragment, so it is exact at any field of view).
#include "lib/bright_output.glsl"
in vec2 ndc;
layout(location = 0) out vec4 color;
uniform samplerCube environment;
uniform mat4 inverseViewProjection;  // inverse(projection * mat4(mat3(view)))
void main() {
  vec4 d = inverseViewProjection * vec4(ndc, 1.0, 1.0);
  color = vec4(texture(environment, normalize(d.xyz / d.w)).rgb, 1.0);
  writeBright(color.rgb);
}
