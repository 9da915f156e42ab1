#include "preview/passes/gpu_scene.h"

namespace probe::preview {

namespace {

// A face's texels as RGBA float, the layout GL takes (grey and two-channel images widened).
void faceRgba(const Image& face, std::vector<float>& out) {
  const std::size_t n = face.pixelCount();
  out.resize(n * 4);
  const int c = face.channels;
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = face.pixels.data() + i * static_cast<std::size_t>(c);
    float* q = out.data() + i * 4;
    q[0] = p[0];
    q[1] = c >= 3 ? p[1] : p[0];
    q[2] = c >= 3 ? p[2] : p[0];
    q[3] = 1.0f;
  }
}

}  // namespace

gl::Texture uploadCubeChain(const std::vector<Cubemap>& chain, GLenum internalFormat,
                            bool generateLowerLevels, float scale) {
  gl::Texture texture = gl::makeTexture();
  glBindTexture(GL_TEXTURE_CUBE_MAP, texture.get());
  const int count = generateLowerLevels ? 1 : static_cast<int>(chain.size());
  std::vector<float> rgba;
  for (int level = 0; level < count; ++level) {
    const Cubemap& c = chain[static_cast<std::size_t>(level)];
    for (int f = 0; f < 6; ++f) {
      faceRgba(c.faces[static_cast<std::size_t>(f)], rgba);
      if (scale != 1.0f)
        for (float& v : rgba) v *= scale;
      glTexImage2D(static_cast<GLenum>(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f), level,
                   static_cast<GLint>(internalFormat), c.size, c.size, 0, GL_RGBA, GL_FLOAT,
                   rgba.data());
    }
  }
  if (generateLowerLevels) glGenerateMipmap(GL_TEXTURE_CUBE_MAP);
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
    glTexParameteri(GL_TEXTURE_CUBE_MAP, wrap, GL_CLAMP_TO_EDGE);
  if (!generateLowerLevels) glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAX_LEVEL, count - 1);
  return texture;
}

MeshBuffers uploadMesh(const MeshData& mesh) {
  std::vector<float> interleaved;
  interleaved.reserve(mesh.positions.size() * 6);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::vec3& p = mesh.positions[i];
    const glm::vec3& n = mesh.normals[i];
    interleaved.insert(interleaved.end(), {p.x, p.y, p.z, n.x, n.y, n.z});
  }
  MeshBuffers b;
  b.vao = gl::makeVertexArray();
  b.vertices = gl::makeBuffer();
  b.indices = gl::makeBuffer();
  glBindVertexArray(b.vao.get());
  glBindBuffer(GL_ARRAY_BUFFER, b.vertices.get());
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)),
               interleaved.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, b.indices.get());
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
               mesh.indices.data(), GL_STATIC_DRAW);
  const GLsizei stride = 6 * sizeof(float);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<const void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  b.indexCount = static_cast<GLsizei>(mesh.indices.size());
  b.closed = mesh.closed;
  return b;
}

}  // namespace probe::preview
