#version 330 core
// World-space position and normal, interpolated for the fragment shader, which computes the
// incident, reflected and refracted vectors per fragment (the seed demo's per-vertex vectors
// were wrong on coarse meshes). placement: xyz a translation, w a uniform scale (the
// chrome-grey reference balls; (0, 0, 0, 1) for the object), so normals are unchanged.
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 viewProjection;
uniform vec4 placement;
out vec3 worldPosition;
out vec3 worldNormal;
void main() {
  worldPosition = placement.xyz + placement.w * position;  // the mesh is centred and scaled to the unit sphere
  worldNormal = normal;
  gl_Position = viewProjection * vec4(worldPosition, 1.0);
}
