#version 330 core
// World-space position and normal, interpolated for the fragment shader, which computes the
// incident, reflected and refracted vectors per fragment (the seed demo's per-vertex vectors
// were wrong on coarse meshes).
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 viewProjection;
out vec3 worldPosition;
out vec3 worldNormal;
void main() {
  worldPosition = position;  // the mesh is already centred and scaled to the unit sphere
  worldNormal = normal;
  gl_Position = viewProjection * vec4(position, 1.0);
}
