#version 330 core
// Depth of field, step 1 at half resolution: the scene's 2 x 2 mean, and in alpha the signed
// radius (half-resolution pixels) of the nearest of the four texels' circles of confusion.
#include "lib/dof.glsl"
in vec2 uv;
out vec4 color;
uniform sampler2D scene;
uniform sampler2D depth;
uniform float nearPlane;
uniform float farPlane;
uniform float focus;
uniform float cocScale;
uniform float maxRadius;  // half-resolution pixels
void main() {
  ivec2 size = textureSize(depth, 0) - 1;
  ivec2 p = ivec2(gl_FragCoord.xy) * 2;
  float d = min(min(texelFetch(depth, min(p, size), 0).r, texelFetch(depth, min(p + ivec2(1, 0), size), 0).r),
                min(texelFetch(depth, min(p + ivec2(0, 1), size), 0).r, texelFetch(depth, min(p + ivec2(1, 1), size), 0).r));
  float r = 0.25 * cocPixels(viewDistance(d, nearPlane, farPlane), focus, cocScale);
  color = vec4(texture(scene, uv).rgb, clamp(r, -maxRadius, maxRadius));
}
