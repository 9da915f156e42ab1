#include "preview/mesh.h"

#include <assimp/config.h>
#include <assimp/mesh.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstring>
#include <exception>
#include <glm/geometric.hpp>
#include <limits>
#include <new>
#include <numbers>
#include <system_error>
#include <unordered_map>
#include <unordered_set>

#include "probe/core/error.h"

namespace probe::preview {
namespace fs = std::filesystem;
namespace {

// Built-in meshes are bounded like files, so a typo in a slice count cannot take all memory.
void checkBuiltinSize(const char* what, double vertices) {
  if (vertices > static_cast<double>(MeshLimits{}.maxVertices))
    throw Error(std::string(what) + " would have " + std::to_string(vertices) +
                " vertices, over the limit of " + std::to_string(MeshLimits{}.maxVertices));
}

bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// Below this squared length a normal has no usable direction (floats from files are rarely
// exactly zero when they are meant to be).
constexpr float kMinNormalLength2 = 1e-20f;

// Keeps the triangles whose three corners are finite and distinct, then the vertices they use,
// in their first-use order, so NaN positions cannot reach the bounding box.
void dropBadTriangles(MeshData& m) {
  std::vector<std::uint32_t> kept;
  kept.reserve(m.indices.size());
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const std::uint32_t a = m.indices[t], b = m.indices[t + 1], c = m.indices[t + 2];
    if (!finite(m.positions[a]) || !finite(m.positions[b]) || !finite(m.positions[c])) continue;
    if (a == b || b == c || a == c) continue;
    kept.insert(kept.end(), {a, b, c});
  }
  constexpr std::uint32_t kUnused = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> remap(m.positions.size(), kUnused);
  std::vector<glm::vec3> positions, normals;
  positions.reserve(m.positions.size());
  normals.reserve(m.positions.size());
  for (auto& i : kept) {
    if (remap[i] == kUnused) {
      remap[i] = static_cast<std::uint32_t>(positions.size());
      positions.push_back(m.positions[i]);
      normals.push_back(m.normals[i]);
    }
    i = remap[i];
  }
  m.indices = std::move(kept);
  m.positions = std::move(positions);
  m.normals = std::move(normals);
}

// Unit normals everywhere: file normals renormalised (transforms with scale leave them long or
// short); zero or non-finite ones replaced by the area-weighted mean of the normals of the
// triangles around the vertex, which is what a smooth-shading generator would have given.
void repairNormals(MeshData& m) {
  std::vector<std::size_t> bad;
  for (std::size_t i = 0; i < m.normals.size(); ++i) {
    glm::vec3& n = m.normals[i];
    const float len2 = finite(n) ? glm::dot(n, n) : 0.0f;
    if (len2 > kMinNormalLength2 && std::isfinite(len2)) {
      n /= std::sqrt(len2);
    } else {
      n = glm::vec3(0.0f);
      bad.push_back(i);
    }
  }
  if (bad.empty()) return;
  std::vector<char> isBad(m.normals.size(), 0);
  for (auto i : bad) isBad[i] = 1;
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const std::uint32_t a = m.indices[t], b = m.indices[t + 1], c = m.indices[t + 2];
    if (!isBad[a] && !isBad[b] && !isBad[c]) continue;
    // Twice the area times the face normal: larger faces weigh more.
    const glm::vec3 f =
        glm::cross(m.positions[b] - m.positions[a], m.positions[c] - m.positions[a]);
    if (!finite(f)) continue;
    for (auto v : {a, b, c})
      if (isBad[v]) m.normals[v] += f;
  }
  for (auto i : bad) {
    glm::vec3& n = m.normals[i];
    const float len2 = glm::dot(n, n);
    // A vertex only of zero-area triangles has no direction of its own; any unit vector keeps
    // the shader's normalize() defined, and such a vertex covers no pixels anyway.
    n = (len2 > 0.0f && std::isfinite(len2)) ? n / std::sqrt(len2) : glm::vec3(0.0f, 1.0f, 0.0f);
  }
}

std::string bytesText(std::uintmax_t bytes) { return std::to_string(bytes) + " bytes"; }

}  // namespace

const std::vector<std::string>& builtinMeshNames() {
  static const std::vector<std::string> names{"sphere", "torus"};
  return names;
}

MeshData makeSphere(int slices, int stacks) {
  if (slices < 3 || stacks < 2)
    throw Error("sphere needs at least 3 slices and 2 stacks, not " + std::to_string(slices) +
                " and " + std::to_string(stacks));
  checkBuiltinSize("sphere", static_cast<double>(slices) * (stacks - 1) + 2);
  MeshData m;
  m.name = "sphere";
  const auto ns = static_cast<std::uint32_t>(slices);
  const auto rings = static_cast<std::uint32_t>(stacks - 1);  // latitude rings between the poles
  m.positions.reserve(ns * rings + 2);
  // theta from +Y (0) to -Y (pi), phi around +Y; computed in double so |p| is 1 to float rounding.
  m.positions.emplace_back(0.0f, 1.0f, 0.0f);
  for (std::uint32_t j = 1; j <= rings; ++j) {
    const double theta = std::numbers::pi * j / stacks;
    for (std::uint32_t i = 0; i < ns; ++i) {
      const double phi = 2.0 * std::numbers::pi * i / slices;
      m.positions.emplace_back(std::sin(theta) * std::cos(phi), std::cos(theta),
                               std::sin(theta) * std::sin(phi));
    }
  }
  m.positions.emplace_back(0.0f, -1.0f, 0.0f);
  m.normals = m.positions;

  // Vertex (ring j, slice i); along +phi then +theta (down) is counter-clockwise from outside,
  // since cross(dp/dphi, dp/dtheta) points away from the centre.
  const std::uint32_t top = 0, bottom = ns * rings + 1;
  auto at = [&](std::uint32_t j, std::uint32_t i) { return 1 + (j - 1) * ns + i % ns; };
  m.indices.reserve(6u * ns * rings);
  for (std::uint32_t i = 0; i < ns; ++i)
    m.indices.insert(m.indices.end(), {top, at(1, i + 1), at(1, i)});
  for (std::uint32_t j = 1; j < rings; ++j)
    for (std::uint32_t i = 0; i < ns; ++i)
      m.indices.insert(m.indices.end(), {at(j, i), at(j, i + 1), at(j + 1, i), at(j, i + 1),
                                         at(j + 1, i + 1), at(j + 1, i)});
  for (std::uint32_t i = 0; i < ns; ++i)
    m.indices.insert(m.indices.end(), {at(rings, i), at(rings, i + 1), bottom});
  m.closed = isClosedAndOriented(m);
  return m;
}

MeshData makeTorus(float tubeRatio, int rings, int sides) {
  if (!(tubeRatio > 0.0f && tubeRatio < 1.0f))
    throw Error("torus tube ratio must be between 0 and 1 (exclusive), not " +
                std::to_string(tubeRatio));
  if (rings < 3 || sides < 3)
    throw Error("torus needs at least 3 rings and 3 sides, not " + std::to_string(rings) + " and " +
                std::to_string(sides));
  checkBuiltinSize("torus", static_cast<double>(rings) * sides);
  MeshData m;
  m.name = "torus";
  const double R = 1.0 / (1.0 + tubeRatio), r = tubeRatio * R;  // R + r == 1
  const auto nu = static_cast<std::uint32_t>(rings), nv = static_cast<std::uint32_t>(sides);
  m.positions.reserve(nu * nv);
  m.normals.reserve(nu * nv);
  // u around +Y, v around the tube from the outer equator (v = 0) upwards.
  for (std::uint32_t i = 0; i < nu; ++i) {
    const double u = 2.0 * std::numbers::pi * i / rings, cu = std::cos(u), su = std::sin(u);
    for (std::uint32_t j = 0; j < nv; ++j) {
      const double v = 2.0 * std::numbers::pi * j / sides, cv = std::cos(v), sv = std::sin(v);
      m.positions.emplace_back((R + r * cv) * cu, r * sv, (R + r * cv) * su);
      m.normals.emplace_back(cv * cu, sv, cv * su);
    }
  }
  // cross(dp/dv, dp/du) points out of the tube, so +v then +u is counter-clockwise from outside.
  auto at = [&](std::uint32_t i, std::uint32_t j) { return (i % nu) * nv + j % nv; };
  m.indices.reserve(6u * nu * nv);
  for (std::uint32_t i = 0; i < nu; ++i)
    for (std::uint32_t j = 0; j < nv; ++j)
      m.indices.insert(m.indices.end(), {at(i, j), at(i, j + 1), at(i + 1, j), at(i, j + 1),
                                         at(i + 1, j + 1), at(i + 1, j)});
  m.closed = isClosedAndOriented(m);
  return m;
}

void fitToUnitSphere(MeshData& m) {
  if (m.positions.empty()) return;
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
  for (const auto& p : m.positions) {
    if (!finite(p)) throw Error(m.name, "a vertex position is not finite");
    lo = glm::min(lo, glm::dvec3(p));
    hi = glm::max(hi, glm::dvec3(p));
  }
  const glm::dvec3 centre = 0.5 * (lo + hi);
  double r2 = 0;
  for (const auto& p : m.positions) {
    const glm::dvec3 d = glm::dvec3(p) - centre;
    r2 = std::max(r2, glm::dot(d, d));
  }
  if (!(r2 > 0)) throw Error(m.name, "all vertices are at one point");
  // Double throughout so the farthest vertex lands at 1 to float rounding, whatever the scale.
  const double scale = 1.0 / std::sqrt(r2);
  for (auto& p : m.positions) p = glm::vec3((glm::dvec3(p) - centre) * scale);
}

MeshData loadMesh(const fs::path& file, const MeshLimits& limits) {
  std::error_code ec;
  const auto status = fs::status(file, ec);
  if (!fs::exists(status)) throw Error(file, "not found");
  if (fs::is_directory(status)) throw Error(file, "is a directory, not a mesh file");
  const auto bytes = fs::file_size(file, ec);
  if (ec) throw Error(file, "cannot read mesh: " + ec.message());
  if (bytes == 0) throw Error(file, "cannot read mesh: the file is empty");
  if (bytes > limits.maxFileBytes)
    throw Error(file, "mesh file of " + bytesText(bytes) + " is over the limit of " +
                          bytesText(limits.maxFileBytes));

  Assimp::Importer importer;
  // Only positions and normals are used: dropping the rest lets JoinIdenticalVertices weld
  // vertices that differ only in UVs or colours, and saves their memory.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                              aiComponent_TANGENTS_AND_BITANGENTS | aiComponent_COLORS |
                                  aiComponent_TEXCOORDS | aiComponent_BONEWEIGHTS |
                                  aiComponent_ANIMATIONS | aiComponent_TEXTURES |
                                  aiComponent_LIGHTS | aiComponent_CAMERAS);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Degenerate triangles are removed, not turned into lines and points. The area test is off:
  // its threshold is absolute (1e-6), so it would eat the valid small triangles of a model in
  // metres, like the Stanford bunny; zero-area triangles are harmless to draw.
  importer.SetPropertyBool(AI_CONFIG_PP_FD_REMOVE, true);
  importer.SetPropertyBool(AI_CONFIG_PP_FD_CHECKAREA, false);
  // No logger is attached on purpose: without one Assimp writes nothing to stdout or stderr,
  // and its reason for failing comes back through GetErrorString(). FindInvalidData is left out:
  // it deletes a whole mesh for one NaN position and a whole normal array for one zero normal,
  // where dropBadTriangles and repairNormals below lose only what is bad.
  constexpr unsigned kFlags = aiProcess_ValidateDataStructure | aiProcess_RemoveComponent |
                              aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                              aiProcess_GenSmoothNormals | aiProcess_PreTransformVertices |
                              aiProcess_SortByPType | aiProcess_FindDegenerates;
  const aiScene* scene = nullptr;
  auto readFailed = [&] {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "unknown error";
    return Error(file, "cannot read mesh: " + why);
  };
  try {
    // Read first, post-process second: a file of only points, lines or vertices is then told
    // apart ("no triangles") from one Assimp cannot make sense of, which validation would
    // report in its own words ("aiScene::mNumMeshes is 0").
    scene = importer.ReadFile(file.string(), 0);
    if (!scene) throw readFailed();
    bool anyPolygon = false;
    for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
      // The primitive types are recounted from the faces: the OBJ reader leaves the flag of a
      // truncated last face ("f 12") out, and validation would refuse the whole file for it.
      // The scene is the importer's to change; post-processing changes it in place anyway.
      aiMesh* mesh = const_cast<aiMesh*>(scene->mMeshes[k]);
      unsigned types = 0;
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const unsigned n = mesh->mFaces[f].mNumIndices;
        types |= n == 1   ? aiPrimitiveType_POINT
                 : n == 2 ? aiPrimitiveType_LINE
                 : n == 3 ? aiPrimitiveType_TRIANGLE
                          : aiPrimitiveType_POLYGON;
      }
      if (mesh->mNumFaces > 0) mesh->mPrimitiveTypes = types;
      anyPolygon = anyPolygon || (types & (aiPrimitiveType_TRIANGLE | aiPrimitiveType_POLYGON));
    }
    if (!anyPolygon) throw Error(file, "no triangles");
    scene = importer.ApplyPostProcessing(kFlags);
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw Error(file, "cannot read mesh: out of memory");
  } catch (const std::exception& e) {
    // Assimp catches its own errors, but a third-party decoder inside it may still throw.
    throw Error(file, std::string("cannot read mesh: ") + e.what());
  }
  if (!scene) throw readFailed();

  std::size_t vertices = 0, triangles = 0;
  for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
    const aiMesh* mesh = scene->mMeshes[k];
    if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    vertices += mesh->mNumVertices;
    triangles += mesh->mNumFaces;
  }
  if (triangles == 0) throw Error(file, "no triangles");
  // 32-bit indices cap the vertex count whatever the limit says.
  const std::size_t maxVertices =
      std::min<std::size_t>(limits.maxVertices, std::numeric_limits<std::uint32_t>::max());
  if (vertices > maxVertices)
    throw Error(file, "mesh has " + std::to_string(vertices) + " vertices, over the limit of " +
                          std::to_string(maxVertices));
  if (triangles > limits.maxTriangles)
    throw Error(file, "mesh has " + std::to_string(triangles) + " triangles, over the limit of " +
                          std::to_string(limits.maxTriangles));

  MeshData m;
  m.name = file.filename().string();
  m.positions.reserve(vertices);
  m.normals.reserve(vertices);
  m.indices.reserve(3 * triangles);
  for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
    const aiMesh* mesh = scene->mMeshes[k];
    if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      m.positions.emplace_back(p.x, p.y, p.z);
      // Missing normals (GenSmoothNormals skipped a mesh) become zeros, repaired below.
      if (mesh->mNormals) {
        const aiVector3D& n = mesh->mNormals[v];
        m.normals.emplace_back(n.x, n.y, n.z);
      } else {
        m.normals.emplace_back(0.0f);
      }
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      // SortByPType leaves triangle meshes pure; this guards against a mixed one anyway.
      if (face.mNumIndices != 3) continue;
      bool inRange = true;
      for (unsigned c = 0; c < 3; ++c) inRange = inRange && face.mIndices[c] < mesh->mNumVertices;
      if (!inRange) continue;
      m.indices.insert(m.indices.end(),
                       {base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
    }
  }
  importer.FreeScene();  // the copy is made: give the memory back before the passes below

  dropBadTriangles(m);
  if (m.indices.empty()) throw Error(file, "no triangles");
  repairNormals(m);
  try {
    fitToUnitSphere(m);
  } catch (const Error& e) {
    throw Error(file, e.problem());
  }
  m.closed = isClosedAndOriented(m);
  return m;
}

bool isClosedAndOriented(const MeshData& mesh) {
  if (mesh.indices.empty() || mesh.indices.size() % 3 != 0) return false;
  // One id per distinct position (bit for bit: welded vertices share their floats).
  struct Key {
    std::uint32_t x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      return (static_cast<std::size_t>(k.x) * 73856093u) ^
             (static_cast<std::size_t>(k.y) * 19349663u) ^
             (static_cast<std::size_t>(k.z) * 83492791u);
    }
  };
  std::unordered_map<Key, std::uint32_t, Hash> ids;
  ids.reserve(mesh.positions.size());
  std::vector<std::uint32_t> idOf(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    Key k{};
    std::memcpy(&k.x, &mesh.positions[i].x, 4), std::memcpy(&k.y, &mesh.positions[i].y, 4),
        std::memcpy(&k.z, &mesh.positions[i].z, 4);
    idOf[i] = ids.emplace(k, static_cast<std::uint32_t>(ids.size())).first->second;
  }
  // Each directed edge once; then each one's reverse must be there too.
  std::unordered_set<std::uint64_t> edges;
  edges.reserve(mesh.indices.size());
  auto edge = [](std::uint32_t a, std::uint32_t b) {
    return static_cast<std::uint64_t>(a) << 32 | b;
  };
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = idOf[mesh.indices[t + e]], b = idOf[mesh.indices[t + (e + 1) % 3]];
      if (a == b || !edges.insert(edge(a, b)).second)
        return false;  // degenerate, or wound twice the same way
    }
  for (const std::uint64_t e : edges)
    if (!edges.count(edge(static_cast<std::uint32_t>(e), static_cast<std::uint32_t>(e >> 32))))
      return false;
  // Wound counter-clockwise seen from outside: the enclosed signed volume is positive (a closed
  // mesh wound the other way round would have its outside culled).
  double volume = 0;
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
    const glm::dvec3 a(mesh.positions[mesh.indices[t]]), b(mesh.positions[mesh.indices[t + 1]]),
        c(mesh.positions[mesh.indices[t + 2]]);
    volume += glm::dot(a, glm::cross(b, c));
  }
  return volume > 0;
}

MeshData meshByName(const std::string& nameOrPath) {
  if (nameOrPath == "sphere") return makeSphere();
  if (nameOrPath == "torus") return makeTorus();
  return loadMesh(nameOrPath);
}

}  // namespace probe::preview
