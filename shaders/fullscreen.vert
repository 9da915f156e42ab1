#version 330 core
// One triangle that covers the viewport (no vertex buffer: positions from gl_VertexID). `ndc` is
// the fragment's normalised device position; the triangle sits on the far plane (depth 1) so
// that the skybox drawn with it lies behind everything the depth buffer already holds.
out vec2 ndc;
out vec2 uv;
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2)) * 2.0 - 1.0;
  ndc = p;
  uv = p * 0.5 + 0.5;
  gl_Position = vec4(p, 1.0, 1.0);
}
