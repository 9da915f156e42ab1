// Meshes for the previewer: the built-in sphere and torus, and any model file Assimp reads, all
// as one indexed triangle list with unit normals, centred and scaled to fit the unit sphere, so the
// camera and the probe's reflections frame every mesh the same way. No GL here: uploading the
// arrays is the renderer's business.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <glm/vec3.hpp>
#include <string>
#include <vector>

namespace probe::preview {

struct MeshData {
  std::string name;                    // "sphere", "torus", or the file name
  std::vector<glm::vec3> positions;    // centred on the origin, max |p| == 1
  std::vector<glm::vec3> normals;      // unit length, one per position, pointing outwards
  std::vector<std::uint32_t> indices;  // triangles, counter-clockwise seen from outside
  // Closed and consistently wound (isClosedAndOriented): no back face can be seen, so the renderer
  // culls them instead of shading and overdrawing them.
  bool closed = false;
  std::size_t triangleCount() const { return indices.size() / 3; }
};

// Every edge, taking vertices at the same position as one, is used by exactly two triangles, once
// in each direction, and the enclosed signed volume is positive: a closed surface wound
// counter-clockwise seen from outside throughout. An open, inconsistently or inside-out wound mesh
// has back faces that can show, and is drawn two-sided.
bool isClosedAndOriented(const MeshData& mesh);

// Refusals for files too big to be a mesh anyone meant to preview, checked before the arrays
// are copied (the file size before Assimp reads it).
struct MeshLimits {
  std::size_t maxVertices = 20'000'000;
  std::size_t maxTriangles = 40'000'000;
  std::uintmax_t maxFileBytes = 2ull << 30;
};

// UV sphere of radius 1 around +Y: slices around the axis, stacks from pole to pole, one vertex
// per pole, so slices * (stacks - 1) + 2 vertices and 2 * slices * (stacks - 1) triangles.
// Normals equal positions exactly. Needs slices >= 3 and stacks >= 2; throws probe::Error if not.
MeshData makeSphere(int slices = 128, int stacks = 64);

// Ring torus around +Y (lying in the XZ plane): major radius R, tube radius r = tubeRatio * R,
// R + r == 1. rings around the axis, sides around the tube: rings * sides vertices and
// 2 * rings * sides triangles; analytic normals. Needs 0 < tubeRatio < 1 (at 1 the hole closes
// into a point), rings >= 3 and sides >= 3; throws probe::Error if not.
MeshData makeTorus(float tubeRatio = 0.4f, int rings = 128, int sides = 64);

// Reads OBJ, glTF/GLB (Draco-compressed included) and whatever else Assimp reads: every triangle
// mesh of the scene under its node transforms, merged. Normals are generated where the file has
// none and repaired where they are zero or not finite; triangles with a non-finite vertex are
// dropped; the file's winding is kept as it is. Throws probe::Error ("FILE: problem") when the
// file is missing, empty, unreadable, has no triangles or exceeds the limits.
MeshData loadMesh(const std::filesystem::path& file, const MeshLimits& limits = {});

// "sphere" and "torus" (builtinMeshNames()) with their default parameters, otherwise a file path
// for loadMesh. The built-in names win over files of the same name: write "./sphere" for a file.
MeshData meshByName(const std::string& nameOrPath);

const std::vector<std::string>& builtinMeshNames();

// Moves the bounding-box centre to the origin and scales so the farthest vertex is at distance 1.
// Nothing to do for an empty mesh; throws probe::Error ("NAME: problem") when every vertex is at
// the same point or a position is not finite.
void fitToUnitSphere(MeshData& mesh);

}  // namespace probe::preview
