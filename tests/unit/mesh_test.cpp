// The previewer's meshes: the analytic sphere and torus (geometry, normals, counts, winding), files
// through Assimp (OBJ, Draco-compressed GLB, generated normals) and every way a file can be bad.
#include "preview/mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <string>
#include <vector>

#include "probe/core/error.h"
#include "support/paths.h"
#include "support/temp_dir.h"

namespace probe::preview {
namespace {

// Positions and normals are floats computed in double: a unit vector is 1 to a few float ulps.
constexpr double kUnitTol = 1e-6;
// Loaded meshes are fitted in double and rounded to float: the farthest |p| and the bbox centre
// are exact to ~1e-7 of the unit radius; 1e-5 is loose enough for any input scale.
constexpr double kFitTol = 1e-5;

std::filesystem::path meshFile(const std::string& name) {
  return test::sharedData() / "meshes" / name;
}

// Every triangle's face normal must agree with the outward direction at its centroid: that is
// what counter-clockwise seen from outside means. Returns how many disagree, and the worst dot.
struct WindingReport {
  std::size_t wrong = 0;
  double worst = 1;
};
template <class Outward>
WindingReport checkWinding(const MeshData& m, Outward outwardAt) {
  WindingReport r;
  for (std::size_t t = 0; t < m.triangleCount(); ++t) {
    const glm::vec3 a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]],
                    c = m.positions[m.indices[3 * t + 2]];
    const glm::vec3 f = glm::normalize(glm::cross(b - a, c - a));
    const double d = glm::dot(f, outwardAt((a + b + c) / 3.0f));
    r.worst = std::min(r.worst, d);
    if (!(d > 0)) ++r.wrong;
  }
  return r;
}

void expectWellFormed(const MeshData& m) {
  ASSERT_EQ(m.positions.size(), m.normals.size()) << m.name;
  ASSERT_EQ(m.indices.size() % 3, 0u) << m.name;
  ASSERT_GT(m.triangleCount(), 0u) << m.name;
  const auto maxIndex = *std::max_element(m.indices.begin(), m.indices.end());
  EXPECT_LT(maxIndex, m.positions.size()) << m.name;
}

double maxNormalLengthError(const MeshData& m) {
  double worst = 0;
  for (const auto& n : m.normals) worst = std::max(worst, std::abs(glm::length(n) - 1.0));
  return worst;
}

// ---- sphere ------------------------------------------------------------------------------------

TEST(MeshSphere, CountsFollowTheFormula) {
  for (auto [slices, stacks] : {std::pair{3, 2}, {8, 5}, {128, 64}}) {
    const MeshData m = makeSphere(slices, stacks);
    expectWellFormed(m);
    EXPECT_EQ(m.positions.size(), static_cast<std::size_t>(slices * (stacks - 1) + 2))
        << slices << " x " << stacks;
    EXPECT_EQ(m.triangleCount(), static_cast<std::size_t>(2 * slices * (stacks - 1)))
        << slices << " x " << stacks;
  }
  EXPECT_EQ(makeSphere().name, "sphere");
}

TEST(MeshSphere, NormalsArePositionsOnTheUnitSphere) {
  const MeshData m = makeSphere();
  double worstRadius = 0;
  std::size_t normalMismatch = 0;
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    worstRadius = std::max(worstRadius, std::abs(glm::length(m.positions[i]) - 1.0));
    if (m.normals[i] != m.positions[i]) ++normalMismatch;  // analytic: bit-for-bit equal
  }
  EXPECT_LT(worstRadius, kUnitTol) << "max | |p| - 1 |";
  EXPECT_EQ(normalMismatch, 0u) << "normals that are not exactly their positions";
}

TEST(MeshSphere, FrontFacesAreCounterClockwiseFromOutside) {
  const MeshData m = makeSphere(16, 9);  // coarse, so the test sees big triangles and the caps
  const auto r = checkWinding(m, [](glm::vec3 c) { return glm::normalize(c); });
  EXPECT_EQ(r.wrong, 0u) << "worst face·outward " << r.worst;
  EXPECT_EQ(checkWinding(makeSphere(), [](glm::vec3 c) { return glm::normalize(c); }).wrong, 0u);
}

TEST(MeshSphere, RejectsTooFewSlicesOrStacks) {
  EXPECT_THROW(makeSphere(2, 8), Error);
  EXPECT_THROW(makeSphere(8, 1), Error);
  EXPECT_THROW(makeSphere(1 << 20, 1 << 20), Error);  // over the vertex limit, not an OOM
}

// ---- torus -------------------------------------------------------------------------------------

TEST(MeshTorus, CountsFollowTheFormula) {
  for (auto [rings, sides] : {std::pair{3, 3}, {12, 7}, {128, 64}}) {
    const MeshData m = makeTorus(0.4f, rings, sides);
    expectWellFormed(m);
    EXPECT_EQ(m.positions.size(), static_cast<std::size_t>(rings * sides));
    EXPECT_EQ(m.triangleCount(), static_cast<std::size_t>(2 * rings * sides));
  }
  EXPECT_EQ(makeTorus().name, "torus");
}

TEST(MeshTorus, PointsLieOnTheTorusWithConsistentNormals) {
  for (float ratio : {0.4f, 0.1f, 0.9f}) {
    const MeshData m = makeTorus(ratio);
    const double R = 1.0 / (1.0 + ratio), r = ratio * R;
    double worstEquation = 0, worstNormal = 0, maxRadius = 0, maxAbsY = 0;
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      const glm::dvec3 p(m.positions[i]), n(m.normals[i]);
      const double rho = std::hypot(p.x, p.z);
      // (sqrt(x^2 + z^2) - R)^2 + y^2 = r^2, as a distance from the tube surface.
      worstEquation = std::max(worstEquation, std::abs(std::hypot(rho - R, p.y) - r));
      // The normal is the unit vector from the tube's core circle to the point.
      const glm::dvec3 core(R * p.x / rho, 0, R * p.z / rho);
      worstNormal = std::max(worstNormal, glm::length(n - (p - core) / r));
      maxRadius = std::max(maxRadius, glm::length(p));
      maxAbsY = std::max(maxAbsY, std::abs(p.y));
    }
    EXPECT_LT(worstEquation, kUnitTol) << "ratio " << ratio;
    EXPECT_LT(worstNormal, 1e-5) << "ratio " << ratio << " (float positions over small r)";
    EXPECT_LT(maxNormalLengthError(m), kUnitTol) << "ratio " << ratio;
    // R + r == 1 and the outer equator has vertices (v = 0), so the farthest point is at 1.
    EXPECT_NEAR(maxRadius, 1.0, kUnitTol) << "ratio " << ratio;
    // Axis +Y: the tube's top is at y = r, nothing higher.
    EXPECT_NEAR(maxAbsY, r, kUnitTol) << "ratio " << ratio;
  }
}

TEST(MeshTorus, FrontFacesAreCounterClockwiseFromOutside) {
  for (float ratio : {0.4f, 0.1f, 0.9f}) {
    const float R = 1.0f / (1.0f + ratio);
    const auto outward = [R](glm::vec3 c) {
      return glm::normalize(c - R * glm::normalize(glm::vec3(c.x, 0, c.z)));
    };
    const auto r = checkWinding(makeTorus(ratio, 12, 7), outward);
    EXPECT_EQ(r.wrong, 0u) << "ratio " << ratio << ", worst face·outward " << r.worst;
    EXPECT_EQ(checkWinding(makeTorus(ratio), outward).wrong, 0u) << "ratio " << ratio;
  }
}

TEST(MeshTorus, RejectsBadParameters) {
  EXPECT_THROW(makeTorus(0.0f), Error);
  EXPECT_THROW(makeTorus(1.0f), Error);
  EXPECT_THROW(makeTorus(std::nanf("")), Error);
  EXPECT_THROW(makeTorus(0.4f, 2, 8), Error);
  EXPECT_THROW(makeTorus(0.4f, 8, 2), Error);
}

// ---- names -------------------------------------------------------------------------------------

TEST(MeshByName, BuiltinsAndFiles) {
  EXPECT_EQ(builtinMeshNames(), (std::vector<std::string>{"sphere", "torus"}));
  const MeshData s = meshByName("sphere");
  EXPECT_EQ(s.name, "sphere");
  EXPECT_EQ(s.positions.size(), makeSphere().positions.size());
  EXPECT_EQ(meshByName("torus").triangleCount(), makeTorus().triangleCount());
  const MeshData b = meshByName(meshFile("bunny.obj").string());
  EXPECT_EQ(b.name, "bunny.obj");
  EXPECT_THROW(meshByName("no-such-mesh.obj"), Error);
}

// ---- fitting -----------------------------------------------------------------------------------

TEST(MeshFit, CentresTheBoundingBoxAndScalesToOne) {
  MeshData m;
  m.name = "box";
  m.positions = {{10, 20, 30}, {14, 20, 30}, {10, 22, 30}, {10, 20, 31}};
  m.normals.assign(4, glm::vec3(0, 0, 1));
  fitToUnitSphere(m);
  // Box centre (12, 21, 30.5); the farthest corner-vertex is at distance sqrt(4 + 1 + 0.25).
  const double s = 1.0 / std::sqrt(5.25);
  EXPECT_NEAR(m.positions[0].x, -2 * s, kUnitTol);
  EXPECT_NEAR(m.positions[1].x, 2 * s, kUnitTol);
  EXPECT_NEAR(m.positions[3].z, 0.5 * s, kUnitTol);
  double maxRadius = 0;
  for (const auto& p : m.positions) maxRadius = std::max<double>(maxRadius, glm::length(p));
  EXPECT_NEAR(maxRadius, 1.0, kUnitTol);

  MeshData point;
  point.positions.assign(3, glm::vec3(1, 2, 3));
  EXPECT_THROW(fitToUnitSphere(point), Error);
  MeshData empty;
  EXPECT_NO_THROW(fitToUnitSphere(empty));
}

// ---- files -------------------------------------------------------------------------------------

void expectErrorNaming(const std::filesystem::path& path, const std::string& problem = "",
                       const MeshLimits& limits = {});

// What every loaded mesh must be, whatever its source: unit normals, fitted, centred.
void expectLoaded(const MeshData& m) {
  expectWellFormed(m);
  EXPECT_LT(maxNormalLengthError(m), kUnitTol) << m.name << ": max | |n| - 1 |";
  glm::dvec3 lo(1e30), hi(-1e30);
  double maxRadius = 0;
  for (const auto& p : m.positions) {
    lo = glm::min(lo, glm::dvec3(p));
    hi = glm::max(hi, glm::dvec3(p));
    maxRadius = std::max<double>(maxRadius, glm::length(p));
  }
  EXPECT_NEAR(maxRadius, 1.0, kFitTol) << m.name;
  const glm::dvec3 c = 0.5 * (lo + hi);
  EXPECT_LT(glm::length(c), kFitTol)
      << m.name << ": bbox centre " << c.x << " " << c.y << " " << c.z;
}

TEST(MeshLoad, TeapotObj) {
  const MeshData m = loadMesh(meshFile("teapot.obj"));
  std::printf("teapot.obj: %zu vertices, %zu triangles\n", m.positions.size(), m.triangleCount());
  expectLoaded(m);
  EXPECT_EQ(m.name, "teapot.obj");
  // 7,850 'v' lines and 8,028 faces (quads and triangles). Welding by position + normal keeps
  // about one vertex per 'v' (a few more where smoothing splits a crease, fewer where the file
  // repeats a position); triangulating gives between one and two triangles per face.
  EXPECT_GE(m.positions.size(), 7000u);
  EXPECT_LE(m.positions.size(), 10000u);
  EXPECT_GE(m.triangleCount(), 8028u);
  EXPECT_LE(m.triangleCount(), 2 * 8028u);
}

TEST(MeshLoad, BunnyObj) {
  const MeshData m = loadMesh(meshFile("bunny.obj"));
  std::printf("bunny.obj: %zu vertices, %zu triangles\n", m.positions.size(), m.triangleCount());
  expectLoaded(m);
  // The file says 2,503 vertices and 4,968 triangles; degenerate ones may be removed.
  EXPECT_GE(m.positions.size(), 2400u);
  EXPECT_LE(m.positions.size(), 2503u);
  EXPECT_GE(m.triangleCount(), 4900u);
  EXPECT_LE(m.triangleCount(), 4968u);
}

TEST(MeshLoad, DragonObj) {
  const MeshData m = loadMesh(meshFile("dragon.obj"));
  std::printf("dragon.obj: %zu vertices, %zu triangles\n", m.positions.size(), m.triangleCount());
  expectLoaded(m);
  // 50,000 vertices and 100,000 triangles in the file.
  EXPECT_GE(m.positions.size(), 49000u);
  EXPECT_LE(m.positions.size(), 50000u);
  EXPECT_GE(m.triangleCount(), 99000u);
  EXPECT_LE(m.triangleCount(), 100000u);
}

TEST(MeshLoad, DracoGlb) {
  for (const char* name : {"bunny.glb", "suzi.glb"}) {
    const MeshData m = loadMesh(meshFile(name));
    std::printf("%s: %zu vertices, %zu triangles\n", name, m.positions.size(), m.triangleCount());
    expectLoaded(m);
    EXPECT_EQ(m.name, name);
    EXPECT_GT(m.triangleCount(), 100u) << name;  // a real model, not a stub
  }
}

// An OBJ with no normals: they are generated, and on a convex solid around the origin they
// point away from it. The faces are CCW from outside, like the files we load.
TEST(MeshLoad, GeneratesMissingNormals) {
  test::TempDir dir;
  const auto path = dir / "tetra.obj";
  test::writeBytes(path,
                   "v 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\n"
                   "f 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n");
  const MeshData m = loadMesh(path);
  expectLoaded(m);
  EXPECT_EQ(m.triangleCount(), 4u);
  std::size_t inward = 0;
  double worst = 1;
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const double d = glm::dot(m.normals[i], glm::normalize(m.positions[i]));
    worst = std::min(worst, d);
    if (!(d > 0)) ++inward;
  }
  EXPECT_EQ(inward, 0u) << "worst n·p/|p| " << worst;
  const auto r = checkWinding(m, [](glm::vec3 c) { return glm::normalize(c); });
  EXPECT_EQ(r.wrong, 0u) << "the file's CCW winding must be kept, worst " << r.worst;
}

// Zero normals in the file are replaced by face normals; NaN vertices take their triangles away.
TEST(MeshLoad, RepairsZeroNormalsAndDropsNanVertices) {
  test::TempDir dir;
  const auto path = dir / "bad.obj";
  test::writeBytes(path,
                   "v 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\nv nan 0 0\n"
                   "vn 0 0 0\n"
                   "f 1//1 2//1 3//1\nf 1//1 4//1 2//1\nf 1//1 3//1 4//1\nf 2//1 4//1 3//1\n"
                   "f 1//1 2//1 5//1\n");
  const MeshData m = loadMesh(path);
  expectLoaded(m);
  EXPECT_EQ(m.triangleCount(), 4u) << "only the NaN vertex's triangle goes";
  EXPECT_EQ(m.positions.size(), 4u) << "and the NaN vertex with it";
  std::size_t inward = 0;
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_TRUE(std::isfinite(glm::length(m.positions[i])));
    // Mean of the face normals around a tetrahedron's corner points away from its centre.
    if (!(glm::dot(m.normals[i], m.positions[i]) > 0)) ++inward;
  }
  EXPECT_EQ(inward, 0u);
}

// OBJ groups without faces become face-less meshes; the faces of the others still count.
TEST(MeshLoad, ObjWithAnEmptyGroupLoads) {
  test::TempDir dir;
  const auto path = dir / "groups.obj";
  test::writeBytes(path,
                   "o empty\nv 5 5 5\n"
                   "o tetra\nv 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\n"
                   "f 2 3 4\nf 2 5 3\nf 2 4 5\nf 3 5 4\n"
                   "o line\nl 2 3\n");
  const MeshData m = loadMesh(path);
  expectLoaded(m);
  EXPECT_EQ(m.triangleCount(), 4u);
  EXPECT_EQ(m.positions.size(), 4u) << "the lone vertex and the line are not part of the mesh";
}

// A mesh whose vertices all coincide has no size to fit.
TEST(MeshLoad, PointSizedMeshThrows) {
  test::TempDir dir;
  const auto path = dir / "dot.obj";
  test::writeBytes(path, "v 1 2 3\nv 1 2 3\nv 1 2 3\nv 1 2 3\nf 1 2 3\nf 1 3 4\n");
  expectErrorNaming(path);
}

// Every failure is a probe::Error naming the file, in one line.
void expectErrorNaming(const std::filesystem::path& path, const std::string& problem,
                       const MeshLimits& limits) {
  try {
    const MeshData m = loadMesh(path, limits);
    ADD_FAILURE() << path << " loaded (" << m.triangleCount() << " triangles), expected an error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.filename().string()), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    if (!problem.empty()) {
      EXPECT_NE(what.find(problem), std::string::npos) << what;
    }
    std::printf("  %s\n", what.c_str());
  }
}

TEST(MeshLoad, MissingEmptyAndGarbageFilesThrow) {
  test::TempDir dir;
  expectErrorNaming(dir / "missing.obj", "not found");
  expectErrorNaming(dir.path(), "directory");
  test::writeBytes(dir / "empty.obj", "");
  expectErrorNaming(dir / "empty.obj", "empty");
  std::string garbage;
  for (int i = 0; i < 4096; ++i) garbage += static_cast<char>((i * 7919 + 13) % 251);
  for (const char* name : {"garbage.obj", "garbage.glb", "garbage.gltf", "garbage.bin"}) {
    test::writeBytes(dir / name, garbage);
    expectErrorNaming(dir / name);
  }
  // Text with no faces is a valid OBJ with nothing to draw.
  test::writeBytes(dir / "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  expectErrorNaming(dir / "points.obj", "no triangles");
}

TEST(MeshLoad, TruncatedFilesThrow) {
  test::TempDir dir;
  for (const char* name : {"bunny.glb", "suzi.glb"}) {
    const std::string bytes = test::readBytes(meshFile(name));
    ASSERT_GT(bytes.size(), 1000u) << name;
    for (std::size_t keep : {std::size_t{12}, bytes.size() / 3, bytes.size() - 100}) {
      const auto path = dir / ("cut-" + std::to_string(keep) + "-" + name);
      test::writeBytes(path, bytes.substr(0, keep));
      expectErrorNaming(path);
    }
    // The right length with the Draco payload overwritten: the decoder must fail cleanly.
    std::string scrambled = bytes;
    for (std::size_t i = scrambled.size() / 2; i < scrambled.size(); ++i)
      scrambled[i] = static_cast<char>(i * 31);
    const auto path = dir / (std::string("scrambled-") + name);
    test::writeBytes(path, scrambled);
    expectErrorNaming(path);
  }
}

// A truncated OBJ is still an OBJ, of fewer faces: it may load, but never crash or go wrong.
TEST(MeshLoad, TruncatedObjLoadsWhatIsThereOrThrows) {
  test::TempDir dir;
  const std::string bytes = test::readBytes(meshFile("bunny.obj"));
  for (std::size_t keep : {std::size_t{100}, bytes.size() / 2 + 7, bytes.size() - 13}) {
    const auto path = dir / ("cut-" + std::to_string(keep) + ".obj");
    test::writeBytes(path, bytes.substr(0, keep));
    try {
      const MeshData m = loadMesh(path);
      expectLoaded(m);
      EXPECT_LT(m.triangleCount(), 4968u) << keep << " bytes";
      // Cut inside the last face line: every earlier face is there (the cut face becomes a
      // point or line, which is dropped, or a triangle of the wrong vertices, which is kept).
      if (keep == bytes.size() - 13) {
        EXPECT_GE(m.triangleCount(), 4967u);
      }
      std::printf("  %zu bytes: %zu triangles\n", keep, m.triangleCount());
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path.filename().string()), std::string::npos);
      std::printf("  %zu bytes: %s\n", keep, e.what());
    }
  }
}

TEST(MeshLoad, LimitsAreEnforced) {
  const auto bunny = meshFile("bunny.obj");
  MeshLimits fewVertices;
  fewVertices.maxVertices = 2502;  // the bunny has 2,503
  expectErrorNaming(bunny, "vertices, over the limit", fewVertices);
  MeshLimits fewTriangles;
  fewTriangles.maxTriangles = 100;
  expectErrorNaming(bunny, "triangles, over the limit", fewTriangles);
  MeshLimits small;
  small.maxFileBytes = 1000;  // the file is about 200 kB
  expectErrorNaming(bunny, "over the limit", small);
}

// Assimp prints nothing unless a logger is attached; the previewer's terminal output is ours.
TEST(MeshLoad, AssimpPrintsNothing) {
  test::TempDir dir;
  test::writeBytes(dir / "garbage.glb", std::string(300, '\x7f'));
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  (void)loadMesh(meshFile("teapot.obj"));  // names a missing default.mtl
  (void)loadMesh(meshFile("suzi.glb"));
  try {
    (void)loadMesh(dir / "garbage.glb");
  } catch (const Error&) {
  }
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
}

}  // namespace
}  // namespace probe::preview

namespace probe::preview {
namespace {

TEST(ClosedMeshes, TheBuiltInsAreClosedAndAnOpenOrFlippedOneIsNot) {
  // Closed meshes have their back faces culled (renderer), so the test must not accept a mesh
  // whose inside can be seen.
  MeshData sphere = makeSphere(32, 16);
  EXPECT_TRUE(sphere.closed);
  EXPECT_TRUE(makeTorus().closed);
  MeshData open = sphere;
  open.indices.resize(open.indices.size() - 3);  // one triangle gone: a hole
  EXPECT_FALSE(isClosedAndOriented(open));
  MeshData flipped = sphere;
  std::swap(flipped.indices[4], flipped.indices[5]);  // one triangle wound the other way
  EXPECT_FALSE(isClosedAndOriented(flipped));
  MeshData insideOut = sphere;
  for (std::size_t t = 0; t < insideOut.indices.size(); t += 3)
    std::swap(insideOut.indices[t + 1], insideOut.indices[t + 2]);
  EXPECT_FALSE(isClosedAndOriented(insideOut)) << "closed, but its outside would be culled";
  // Split vertices (one position, two indices, as at a crease) still close the surface.
  MeshData split = sphere;
  split.positions.push_back(split.positions[split.indices[0]]);
  split.normals.push_back(split.normals[split.indices[0]]);
  split.indices[0] = static_cast<std::uint32_t>(split.positions.size() - 1);
  EXPECT_TRUE(isClosedAndOriented(split));
  // The shared meshes, whichever they are: printed, and a file is loaded with its flag set.
  for (const char* name : {"dragon.obj", "bunny.obj", "teapot.obj", "suzi.glb"}) {
    const MeshData m = loadMesh(test::sharedData() / "meshes" / name);
    EXPECT_EQ(m.closed, isClosedAndOriented(m)) << name;
    std::printf("%s: %zu triangles, %s\n", name, m.triangleCount(),
                m.closed ? "closed" : "open (drawn two-sided)");
  }
}

}  // namespace
}  // namespace probe::preview
