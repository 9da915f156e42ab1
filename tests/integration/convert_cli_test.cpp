// `probe convert` end to end: every output kind from the real probes, `probe info` on what it
// wrote, exact round trips of the gallery crosses, and one clear line for every bad input.
#include <gtest/gtest.h>

#include <Imath/half.h>

#include <cmath>
#include <string>
#include <vector>

#include "probe/core/image_io.h"
#include "probe/layout/cube_io.h"
#include "probe/layout/cubemap.h"
#include "support/paths.h"
#include "support/run.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

namespace fs = std::filesystem;
using test::runProbe;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

fs::path probes() { return test::sharedData() / "probes"; }

// A failure: exit 1, one line on stderr naming `what`, no output file left behind.
void expectRefused(const std::vector<std::string>& args, const std::string& what, const fs::path& dir) {
  const auto r = runProbe(args);
  EXPECT_EQ(r.exitCode, 1) << r.err;
  ASSERT_EQ(r.errLines().size(), 1u) << r.err;
  EXPECT_TRUE(contains(r.err, what)) << r.err;
  for (const auto& entry : fs::directory_iterator(dir))
    ADD_FAILURE() << "left behind: " << entry.path().filename() << " after " << r.err;
}

TEST(ConvertCli, EveryOutputKindAndInfoKnowsWhatItIs) {
  test::TempDir dir;
  const std::string source = (probes() / "latlong" / "sunset.exr").string();
  struct Case {
    std::string to, file, infoLayout;
  };
  const std::vector<Case> cases = {
      {"vcross", "s_vcross.exr", "vcross"},    {"hcross", "s_hcross.exr", "hcross"},
      {"cube", "s_cube.exr", "cube"},          {"hstrip", "s_hstrip.exr", "hstrip"},
      {"angular", "s_angular.exr", "angular"}, {"mirrorball", "s_ball.exr", "mirrorball"},
      {"latlong", "s_latlong.exr", "latlong"}, {"ktx2", "s.ktx2", "ktx2 cube map"},
  };
  std::vector<std::string> outputs;
  for (const Case& c : cases) {
    const fs::path out = dir.path() / c.file;
    const auto r = runProbe({"convert", source, "--to", c.to, "-o", out.string()});
    ASSERT_EQ(r.exitCode, 0) << c.to << ": " << r.err;
    EXPECT_TRUE(contains(r.out, "912 negative")) << "invalid pixels are reported: " << r.out;
    outputs.push_back(out.string());
  }
  std::vector<std::string> args = {"info"};
  args.insert(args.end(), outputs.begin(), outputs.end());
  const auto info = runProbe(args);
  ASSERT_EQ(info.exitCode, 0) << info.err;
  std::size_t at = 0;
  for (const Case& c : cases) {
    at = info.out.find(c.file, at);
    ASSERT_NE(at, std::string::npos) << c.file;
    const std::size_t layout = info.out.find("layout     ", at);
    ASSERT_NE(layout, std::string::npos);
    const std::string line = info.out.substr(layout, info.out.find('\n', layout) - layout);
    EXPECT_TRUE(contains(line, "layout     " + c.infoLayout)) << c.file << ": " << line;
  }
  // Default sizes follow the source: a 512-wide lat-long gives 128-texel faces.
  const Image cross = readImage(dir.path() / "s_vcross.exr");
  EXPECT_EQ(cross.width, 384);
  EXPECT_EQ(cross.height, 512);
  EXPECT_EQ(readKtx2Header(dir.path() / "s.ktx2").faceSize, 128);
}

TEST(ConvertCli, GalleryCrossesSurviveKtx2AndFacesExactly) {
  test::TempDir dir;
  for (const char* name : {"grace_cross", "rnl_cross", "stpeters_cross"}) {
    const fs::path cross = probes() / "cross" / (std::string(name) + ".hdr");
    const fs::path ktx = dir.path() / (std::string(name) + ".ktx2");
    const std::string faces = (dir.path() / (std::string(name) + "_{face}.exr")).string();
    const fs::path back = dir.path() / (std::string(name) + "_back.exr");
    const fs::path back2 = dir.path() / (std::string(name) + "_back2.exr");
    ASSERT_EQ(runProbe({"convert", cross.string(), "-o", ktx.string(), "-q"}).exitCode, 0);
    ASSERT_EQ(runProbe({"convert", ktx.string(), "--to", "vcross", "-o", back.string(), "-q"}).exitCode, 0);
    ASSERT_EQ(runProbe({"convert", cross.string(), "-o", faces, "-q"}).exitCode, 0);
    ASSERT_EQ(runProbe({"convert", faces, "--to", "vcross", "-o", back2.string(), "-q"}).exitCode, 0);
    const Image original = readImage(cross), a = readImage(back), b = readImage(back2);
    ASSERT_EQ(a.width, original.width);
    ASSERT_EQ(a.height, original.height);
    const LayoutGeometry g = LayoutGeometry::of(Layout::VCross, original.width, original.height);
    long compared = 0;
    for (int y = 0; y < original.height; ++y)
      for (int x = 0; x < original.width; ++x) {
        if (!pixelToDirection(g, x + 0.5, y + 0.5)) continue;  // the credit text in empty cells
        for (int k = 0; k < 3; ++k) {
          const float want = half(std::max(0.0f, original.at(x, y, k)));
          ASSERT_EQ(a.at(x, y, k), want) << name << " via KTX2 at " << x << "," << y;
          ASSERT_EQ(b.at(x, y, k), want) << name << " via faces at " << x << "," << y;
          ++compared;
        }
      }
    EXPECT_EQ(compared, 6L * 256 * 256 * 3);
  }
}

TEST(ConvertCli, TheCrossAndTheAngularMapOfOneSceneAgree) {
  // rnl_cross and rnl_probe are the same grove in the gallery's two layouts: converted to one
  // lat-long they must match far better than with either turned round (a convention check on
  // real data).
  test::TempDir dir;
  const fs::path a = dir.path() / "cross.exr", b = dir.path() / "angular.exr", c = dir.path() / "turned.exr";
  ASSERT_EQ(runProbe({"convert", (probes() / "cross" / "rnl_cross.hdr").string(), "--to", "latlong", "--size", "512",
                      "-o", a.string(), "-q"}).exitCode, 0);
  ASSERT_EQ(runProbe({"convert", (probes() / "angular" / "rnl_probe.hdr").string(), "--from", "angular", "--to",
                      "latlong", "--size", "512", "-o", b.string(), "-q"}).exitCode, 0);
  ASSERT_EQ(runProbe({"convert", (probes() / "angular" / "rnl_probe.hdr").string(), "--from", "angular", "--to",
                      "latlong", "--size", "512", "--rotate", "180,0,0", "-o", c.string(), "-q"}).exitCode, 0);
  const Image x = readImage(a), y = readImage(b), z = readImage(c);
  auto correlation = [](const Image& p, const Image& q) {
    double sp = 0, sq = 0, spp = 0, sqq = 0, spq = 0;
    long n = 0;
    for (int r = 32; r < p.height - 32; ++r)  // away from the poles
      for (int col = 0; col < p.width; ++col) {
        const double u = std::log(1e-3 + p.at(col, r, 1)), v = std::log(1e-3 + q.at(col, r, 1));
        sp += u, sq += v, spp += u * u, sqq += v * v, spq += u * v;
        ++n;
      }
    const double cov = spq / n - sp / n * sq / n;
    return cov / std::sqrt((spp / n - sp / n * sp / n) * (sqq / n - sq / n * sq / n));
  };
  const double same = correlation(x, y), turned = correlation(x, z);
  std::printf("rnl cross vs angular: correlation %.3f (turned round: %.3f)\n", same, turned);
  EXPECT_GT(same, 0.9);
  EXPECT_GT(same, turned + 0.2);
}

TEST(ConvertCli, BadInputGetsOneLineAndNoOutput) {
  test::TempDir work, out;
  const fs::path latlong = probes() / "latlong" / "studio.exr";
  // A layout that does not fit the aspect ratio.
  expectRefused({"convert", latlong.string(), "--from", "vcross", "--to", "latlong", "-o", (out / "a.exr").string()},
                "does not fit vcross", out.path());
  // Faces of different sizes, and a missing face.
  ASSERT_EQ(runProbe({"convert", latlong.string(), "-o", (work / "f_{face}.exr").string(), "-q"}).exitCode, 0);
  ASSERT_EQ(runProbe({"convert", latlong.string(), "--size", "32", "-o", (work / "g_{face}.exr").string(), "-q"}).exitCode, 0);
  fs::copy_file(work / "g_ny.exr", work / "f_ny.exr", fs::copy_options::overwrite_existing);
  expectRefused({"convert", (work / "f_{face}.exr").string(), "--to", "latlong", "-o", (out / "b.exr").string()},
                "f_ny.exr", out.path());
  fs::remove(work / "g_pz.exr");
  expectRefused({"convert", (work / "g_{face}.exr").string(), "--to", "latlong", "-o", (out / "c.exr").string()},
                "g_pz.exr: no such file", out.path());
  // A ball circle outside the image.
  expectRefused({"convert", (probes() / "angular" / "rnl_probe.hdr").string(), "--from", "mirrorball", "--ball",
                 "800,450,300", "--to", "latlong", "-o", (out / "d.exr").string()},
                "lies outside the 900 x 900 image", out.path());
  // A square image whose content does not decide.
  expectRefused({"convert", (probes() / "angular" / "rnl_probe.hdr").string(), "--to", "latlong", "-o",
                 (out / "e.exr").string()},
                "--from angular or --from mirrorball", out.path());
  // An output that cannot be written: nothing is left beside it either.
  expectRefused({"convert", latlong.string(), "-o", (out / "missing" / "f.ktx2").string()}, "f.ktx2", out.path());
  // No output layout.
  expectRefused({"convert", latlong.string(), "-o", (out / "g.exr").string()}, "--to", out.path());
  // A corrupt input.
  test::writeBytes(work / "bad.exr", "not an exr at all");
  expectRefused({"convert", (work / "bad.exr").string(), "--to", "latlong", "-o", (out / "h.exr").string()},
                "bad.exr", out.path());
}

TEST(ConvertCli, MirrorBallRimIsReportedAndRotationApplies) {
  test::TempDir dir;
  const fs::path ball = dir.path() / "ball.exr", back = dir.path() / "back.exr";
  ASSERT_EQ(runProbe({"convert", (probes() / "latlong" / "studio.exr").string(), "--to", "mirrorball", "-o",
                      ball.string(), "-q"}).exitCode, 0);
  const auto r = runProbe({"convert", ball.string(), "--to", "latlong", "--rotate", "30,0,0", "-o", back.string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "mirror ball:")) << r.out;
  EXPECT_TRUE(contains(r.out, "151 degrees")) << r.out;
}

}  // namespace
}  // namespace probe
