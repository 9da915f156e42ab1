// `probe convert` against OpenEXR's own `exrenvmap` (Debian package openexr): an envmap=cube
// written by probe must read back in exrenvmap as the environment it was made from, and a cube
// exrenvmap wrote must read back in probe the same way. The environment's colour is its own
// direction (RGB = direction + 1.5), so every texel of the result says which direction it shows:
// a face turned or flipped inside its slot shows up as tens of degrees of error on that face.
// exrenvmap missing is a failure, not a skip (scripts/install-deps.sh installs it).
#include <ImfEnvmap.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "probe/core/image_io.h"
#include "probe/layout/directions.h"
#include "support/run.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

namespace fs = std::filesystem;
using test::runProbe;
using test::shellQuote;

constexpr double kDegrees = 180 / 3.14159265358979323846;
constexpr float kOffset = 1.5f;  // colour = unit direction + 1.5: every channel positive

std::optional<fs::path> findExrenvmap() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / "exrenvmap";
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
  }
  return std::nullopt;
}

// `exrenvmap ARGS...`; its output goes to `log`, returned on failure.
int runExrenvmap(const fs::path& tool, const std::vector<std::string>& args, const fs::path& log) {
  std::string command = shellQuote(tool.string());
  for (const auto& a : args) command += " " + shellQuote(a);
  command += " </dev/null >" + shellQuote(log.string()) + " 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

Vec3 unit(Vec3 v) {
  const double n = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
  return {v.x / n, v.y / n, v.z / n};
}

// The OpenEXR face (ImfEnvmap's order +X -X +Y -Y +Z -Z) a direction lies on.
int faceOf(const Vec3& d) {
  const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
  if (ax >= ay && ax >= az) return d.x > 0 ? 0 : 1;
  if (ay >= az) return d.y > 0 ? 2 : 3;
  return d.z > 0 ? 4 : 5;
}

const char* const kFaceNames[6] = {"+X", "-X", "+Y", "-Y", "+Z", "-Z"};

struct FaceErrors {
  std::array<double, 6> sum{}, max{};
  std::array<long, 6> count{};
  void add(const Vec3& want, const float* rgb) {
    const Vec3 got = unit({rgb[0] - kOffset, rgb[1] - kOffset, rgb[2] - kOffset});
    const Vec3 w = unit(want);
    const double c = std::clamp(got.x * w.x + got.y * w.y + got.z * w.z, -1.0, 1.0);
    const double e = std::acos(c) * kDegrees;
    const int f = faceOf(w);
    sum[f] += e;
    max[f] = std::max(max[f], e);
    ++count[f];
  }
  double mean(int f) const { return count[f] ? sum[f] / count[f] : 0; }
  double overall() const {
    double s = 0;
    long n = 0;
    for (int f = 0; f < 6; ++f) {
      s += sum[f];
      n += count[f];
    }
    return n ? s / n : 0;
  }
  // Prints the measured errors and checks them: every face, and the whole sphere, within a
  // degree on average, and no texel two degrees off.
  void check(const std::string& what) const {
    for (int f = 0; f < 6; ++f) {
      std::printf("%s: %s mean %.3f max %.3f degrees (%ld texels)\n", what.c_str(), kFaceNames[f],
                  mean(f), max[f], count[f]);
      EXPECT_GT(count[f], 100) << what << " " << kFaceNames[f];
      EXPECT_LT(mean(f), 1.0) << what << ": face " << kFaceNames[f] << " is turned or flipped";
      // Agreeing, the worst texel is a tenth of a degree off (64-texel faces); a face shifted by
      // a texel or flipped along one edge would show here first.
      EXPECT_LT(max[f], 2.0) << what << ": face " << kFaceNames[f];
    }
    std::printf("%s: all faces mean %.3f degrees\n", what.c_str(), overall());
    std::fflush(stdout);
    EXPECT_LT(overall(), 1.0) << what;
  }
};

Image directionImage(int width, int height, auto&& directionAt) {
  Image image(width, height, 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const Vec3 d = unit(directionAt(x, y));
      float* p = image.pixel(x, y);
      p[0] = static_cast<float>(d.x) + kOffset;
      p[1] = static_cast<float>(d.y) + kOffset;
      p[2] = static_cast<float>(d.z) + kOffset;
    }
  return image;
}

// OpenEXR's lat-long (LatLongMap): pixel (x, y) looks along direction(dataWindow, (x, y)).
Vec3 openexrLatLongDirection(int width, int height, int x, int y) {
  const Imath::Box2i window(Imath::V2i(0, 0), Imath::V2i(width - 1, height - 1));
  const Imath::V3f d =
      Imf::LatLongMap::direction(window, Imath::V2f(static_cast<float>(x), static_cast<float>(y)));
  return {d.x, d.y, d.z};
}

TEST(Exrenvmap, ReadsProbesCubeAsTheEnvironmentItWasMadeFrom) {
  const auto tool = findExrenvmap();
  ASSERT_TRUE(tool) << "exrenvmap not found on PATH: install the Debian package openexr "
                       "(scripts/install-deps.sh)";
  test::TempDir dir;
  // A probe-convention lat-long (centre forward, -Z) holding its own directions.
  const LayoutGeometry g = LayoutGeometry::of(Layout::LatLong, 512, 256);
  const Image source = directionImage(
      g.width, g.height, [&](int x, int y) { return *pixelToDirection(g, x + 0.5, y + 0.5); });
  WriteOptions write;
  write.exrPixelType = PixelType::Float;
  writeImage(dir / "dirs.exr", source, write);

  const auto r = runProbe({"convert", (dir / "dirs.exr").string(), "--to", "cube", "--size", "64",
                           "--float", "-o", (dir / "cube.exr").string(), "-q"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  // exrenvmap goes by the file's envmap attribute (no -ci): probe must have written it.
  ASSERT_EQ(runExrenvmap(
                *tool, {"-l", "-w", "256", (dir / "cube.exr").string(), (dir / "ll.exr").string()},
                dir / "log"),
            0)
      << test::readBytes(dir / "log");
  const Image ll = readImage(dir / "ll.exr");
  ASSERT_EQ(ll.width, 256);
  ASSERT_EQ(ll.height, 128);
  ASSERT_GE(ll.channels, 3);
  FaceErrors errors;
  for (int y = 0; y < ll.height; ++y)
    for (int x = 0; x < ll.width; ++x)
      errors.add(openexrLatLongDirection(ll.width, ll.height, x, y), ll.pixel(x, y));
  errors.check("probe cube -> exrenvmap lat-long");
}

TEST(Exrenvmap, MakesCubesThatProbeReadsAsTheEnvironment) {
  const auto tool = findExrenvmap();
  ASSERT_TRUE(tool) << "exrenvmap not found on PATH: install the Debian package openexr "
                       "(scripts/install-deps.sh)";
  test::TempDir dir;
  // An OpenEXR-convention lat-long (exrenvmap -li reads it through LatLongMap).
  const int w = 512, h = 256;
  const Image source =
      directionImage(w, h, [&](int x, int y) { return openexrLatLongDirection(w, h, x, y); });
  WriteOptions write;
  write.exrPixelType = PixelType::Float;
  writeImage(dir / "dirs.exr", source, write);
  ASSERT_EQ(runExrenvmap(
                *tool,
                {"-c", "-li", "-w", "64", (dir / "dirs.exr").string(), (dir / "cube.exr").string()},
                dir / "log"),
            0)
      << test::readBytes(dir / "log");

  // Straight to a lat-long, and through the other cube layouts at the same face size (KTX2,
  // a cross), which must take the OpenEXR faces the same way.
  const LayoutGeometry g = LayoutGeometry::of(Layout::LatLong, 256, 128);
  struct Route {
    std::string name, to, file;
  };
  for (const Route& route : {Route{"direct", "", ""}, Route{"via ktx2", "ktx2", "cube.ktx2"},
                             Route{"via vcross", "vcross", "cross.exr"}}) {
    fs::path from = dir / "cube.exr";
    if (!route.to.empty()) {
      const auto r = runProbe({"convert", from.string(), "--to", route.to, "--float", "-o",
                               (dir / route.file).string(), "-q"});
      ASSERT_EQ(r.exitCode, 0) << route.name << ": " << r.err;
      from = dir / route.file;
    }
    const fs::path out = dir / ("ll_" + std::to_string(route.file.size()) + ".exr");
    const auto r = runProbe({"convert", from.string(), "--to", "latlong", "--size", "256",
                             "--float", "-o", out.string(), "-q"});
    ASSERT_EQ(r.exitCode, 0) << route.name << ": " << r.err;
    const Image ll = readImage(out);
    ASSERT_EQ(ll.width, g.width);
    ASSERT_EQ(ll.height, g.height);
    FaceErrors errors;
    for (int y = 0; y < ll.height; ++y)
      for (int x = 0; x < ll.width; ++x)
        errors.add(*pixelToDirection(g, x + 0.5, y + 0.5), ll.pixel(x, y));
    errors.check("exrenvmap cube -> probe lat-long (" + route.name + ")");
  }
}

}  // namespace
}  // namespace probe
