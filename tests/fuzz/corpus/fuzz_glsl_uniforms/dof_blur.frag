#version 330 core
// Depth of field, step 2 at half resolution: a gather over a disc (Vogel's golden-angle spiral,
// kDofTaps taps) as wide as the texel's own circle of confusion, and at least `reach` half-
// resolution pixels (how far a near field spreads over texels in focus): a tap adds where its own
// circle covers the texel, weighted by 1 / its area, to the far field (in focus or behind the
// focus plane) or the near field (in front of it, with its coverage as alpha).
// probe/display/depth_of_field.h.
in vec2 uv;
out vec4 blurred;  // premultiplied: the composite takes scene x (1 - a) + rgb
uniform sampler2D prepared;
uniform float reach;   // half-resolution pixels
uniform float maxRadius;
const int kTaps = 16;  // probe::display::kDofTaps
// The spiral on the unit disc, made once on the CPU (display::dofTaps): tap i at radius
// z = sqrt((i + 0.5) / kTaps), angle i x the golden angle.
uniform vec3 taps[kTaps];
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy), last = textureSize(prepared, 0) - 1;
  vec4 centre = texelFetch(prepared, p, 0);
  float radius = clamp(max(abs(centre.a), reach), 1.0, maxRadius);
  vec3 farSum = vec3(0.0), nearSum = vec3(0.0);
  float farWeight = 0.0, nearWeight = 0.0, cover = 0.0;
  float tapArea = 3.14159265 * radius * radius / float(kTaps);
  vec2 at = gl_FragCoord.xy;
  // Branch-free (a software rasteriser runs both sides of a branch anyway): a tap whose disc does
  // not reach this texel weighs 0; 1 / (pi r^2) is its weight otherwise, split by its side.
  for (int i = 0; i < kTaps; ++i) {
    vec4 s = texelFetch(prepared, clamp(ivec2(at + taps[i].xy * radius), ivec2(0), last), 0);
    float sr = abs(s.a);
    float w = step(taps[i].z * radius, sr + 0.5) / (3.14159265 * max(sr * sr, 0.25));
    float wFar = s.a >= 0.0 ? w : 0.0, wNear = w - wFar;
    farSum += s.rgb * wFar;
    farWeight += wFar;
    nearSum += s.rgb * wNear;
    nearWeight += wNear;
  }
  cover = nearWeight * tapArea;
  // The far field's share: none where the texel's own circle is under a pixel across (the sharp
  // scene), all of it from 1.5 full-resolution pixels of radius; the near field over it by its
  // coverage. Premultiplied, so the composite needs one tap.
  vec3 far = farWeight > 0.0 ? farSum / farWeight : centre.rgb;
  float farAlpha = clamp(2.0 * abs(centre.a) - 0.5, 0.0, 1.0);
  vec3 near = nearWeight > 0.0 ? nearSum / nearWeight : vec3(0.0);
  float nearAlpha = clamp(cover, 0.0, 1.0);
  blurred = vec4(far * farAlpha * (1.0 - nearAlpha) + near * nearAlpha, 1.0 - (1.0 - farAlpha) * (1.0 - nearAlpha));
}
