#version 330 core
#include "lib/materials.glsl"
#include "lib/bright_output.glsl"
// PROBE_MATERIAL: the material, fixed per compiled variant (a software rasteriser runs every
// branch of a uniform switch); without it the `material` uniform chooses. PROBE_PBR: the
// image-based-lighting variant (MATERIAL_PBR), with its own samplers and uniforms.
#ifndef PROBE_MATERIAL
#define PROBE_MATERIAL material
#endif
in vec3 worldPosition;
in vec3 worldNormal;
layout(location = 0) out vec4 color;
uniform samplerCube environment;
uniform vec3 eye;
uniform vec3 materialColor;
#ifdef PROBE_PBR
uniform samplerCube prefiltered;
uniform sampler2D dfgTable;
uniform float specularLevels;
uniform vec3 irradianceSh[9];
uniform float roughness;
uniform float metallic;
uniform float reflectance;
uniform float specularWeight;
#else
uniform int material;
uniform float reflectFactor;
uniform float eta;
uniform vec3 etaRgb;
uniform float fresnelBias;
uniform float fresnelScale;
uniform float fresnelPower;
#endif
void main() {
  vec3 I = normalize(worldPosition - eye);
  vec3 N = normalize(worldNormal);
#ifdef PROBE_PBR
  color = vec4(shadePbr(I, N, materialColor, roughness, metallic, reflectance, specularWeight, environment, prefiltered,
                        specularLevels, dfgTable, irradianceSh), 1.0);
#else
  color = vec4(shadeMaterial(PROBE_MATERIAL, I, N, environment, materialColor, reflectFactor, eta, etaRgb,
                             fresnelBias, fresnelScale, fresnelPower), 1.0);
#endif
  writeBright(color.rgb);
}
