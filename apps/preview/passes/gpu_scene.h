// What the scene passes draw, on the GPU: the probe's cube maps (the RGBA16F chain and its 8-bit
// twin for the split screen's LDR side), its prefiltered lighting, and the mesh. Renderer's
// setEnvironment / setLighting / setMesh fill it; passes read it.
#pragma once

#include <array>
#include <glm/glm.hpp>
#include <vector>

#include "preview/gl/objects.h"
#include "preview/mesh.h"
#include "probe/layout/cubemap.h"

namespace probe::preview {

struct MeshBuffers {
  gl::VertexArray vao;  // positions at attribute 0, normals at 1
  gl::Buffer vertices, indices;
  GLsizei indexCount = 0;
  bool closed = false;  // MeshData::closed: back faces culled
};

struct LightingTextures {
  gl::Texture specular;  // the GGX-prefiltered chain, one roughness a level
  int levels = 0;
  std::array<glm::vec3, 9> sh{};  // irradiance SH
};

struct GpuScene {
  gl::Texture hdrCube, ldrCube;
  int faceSize = 0;
  float ldrExposureStops = 0;    // what the 8-bit twin was exposed by
  LightingTextures lighting[2];  // the HDR side's, the LDR side's
  MeshBuffers mesh;
};

// A cube map texture from a mip chain (level 0 first), each value times `scale` (GL clamps it
// for a fixed-point format); with generateLowerLevels only level 0 is read and GL makes the rest.
gl::Texture uploadCubeChain(const std::vector<Cubemap>& chain, GLenum internalFormat,
                            bool generateLowerLevels, float scale);
// Interleaved positions and normals in a vertex array.
MeshBuffers uploadMesh(const MeshData& mesh);

}  // namespace probe::preview
