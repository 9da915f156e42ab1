#version 330 core
#include "lib/materials.glsl"
// PROBE_MATERIAL: the material, fixed per compiled variant (a software rasteriser runs every
// branch of a uniform switch); without it the `material` uniform chooses.
#ifndef PROBE_MATERIAL
#define PROBE_MATERIAL material
#endif
in vec3 worldPosition;
in vec3 worldNormal;
out vec4 color;
uniform samplerCube environment;
uniform vec3 eye;
uniform int material;
uniform vec3 materialColor;
uniform float reflectFactor;
uniform float eta;
uniform vec3 etaRgb;
uniform float fresnelBias;
uniform float fresnelScale;
uniform float fresnelPower;
void main() {
  vec3 I = normalize(worldPosition - eye);
  vec3 N = normalize(worldNormal);
  color = vec4(shadeMaterial(PROBE_MATERIAL, I, N, environment, materialColor, reflectFactor, eta, etaRgb,
                             fresnelBias, fresnelScale, fresnelPower), 1.0);
}
