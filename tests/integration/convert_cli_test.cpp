// `probe convert` end to end: every output kind from the real probes, `probe info` on what it
// wrote, exact round trips of the gallery crosses, and one clear line for every bad input.
#include <Imath/half.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "probe/core/image_io.h"
#include "probe/layout/cubemap.h"
#include "probe/layout/directions.h"
#include "probe/layout/ktx2.h"
#include "support/analytic_env.h"
#include "support/paths.h"
#include "support/run.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

namespace fs = std::filesystem;
using test::runProbe;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

fs::path probes() { return test::sharedData() / "probes"; }

// A failure: exit 1, one line on stderr naming `what`, no output file left behind.
void expectRefused(const std::vector<std::string>& args, const std::string& what,
                   const fs::path& dir) {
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
  // The report counts the input's invalid colour samples (R, G, B; alpha is not colour): count
  // them here from the file itself. sunset.exr holds resampling ringing (shared/data README).
  const Image input = readImage(source);
  std::uint64_t negative = 0, nan = 0, inf = 0;
  for (std::size_t p = 0; p < input.pixelCount(); ++p)
    for (int k = 0; k < std::min(input.channels, 3); ++k) {
      const float v = input.pixels[p * input.channels + k];
      if (std::isnan(v))
        ++nan;
      else if (std::isinf(v))
        ++inf;
      else if (v < 0)
        ++negative;
    }
  ASSERT_GT(negative, 0u) << "sunset.exr is the probe with negative ringing";
  const std::string expected = "input had " + std::to_string(negative) + " negative, " +
                               std::to_string(nan) + " NaN, " + std::to_string(inf) +
                               " Inf samples";
  std::vector<std::string> outputs;
  for (const Case& c : cases) {
    const fs::path out = dir.path() / c.file;
    const auto r = runProbe({"convert", source, "--to", c.to, "-o", out.string()});
    ASSERT_EQ(r.exitCode, 0) << c.to << ": " << r.err;
    EXPECT_TRUE(contains(r.out, expected))
        << "expected '" << expected << "' (counted in " << source << ") in: " << r.out;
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
    ASSERT_EQ(
        runProbe({"convert", ktx.string(), "--to", "vcross", "-o", back.string(), "-q"}).exitCode,
        0);
    ASSERT_EQ(runProbe({"convert", cross.string(), "-o", faces, "-q"}).exitCode, 0);
    ASSERT_EQ(runProbe({"convert", faces, "--to", "vcross", "-o", back2.string(), "-q"}).exitCode,
              0);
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
  const fs::path a = dir.path() / "cross.exr", b = dir.path() / "angular.exr",
                 c = dir.path() / "turned.exr";
  ASSERT_EQ(runProbe({"convert", (probes() / "cross" / "rnl_cross.hdr").string(), "--to", "latlong",
                      "--size", "512", "-o", a.string(), "-q"})
                .exitCode,
            0);
  ASSERT_EQ(runProbe({"convert", (probes() / "angular" / "rnl_probe.hdr").string(), "--from",
                      "angular", "--to", "latlong", "--size", "512", "-o", b.string(), "-q"})
                .exitCode,
            0);
  ASSERT_EQ(
      runProbe({"convert", (probes() / "angular" / "rnl_probe.hdr").string(), "--from", "angular",
                "--to", "latlong", "--size", "512", "--rotate", "180,0,0", "-o", c.string(), "-q"})
          .exitCode,
      0);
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
  expectRefused({"convert", latlong.string(), "--from", "vcross", "--to", "latlong", "-o",
                 (out / "a.exr").string()},
                "does not fit vcross", out.path());
  // Faces of different sizes, and a missing face.
  ASSERT_EQ(runProbe({"convert", latlong.string(), "-o", (work / "f_{face}.exr").string(), "-q"})
                .exitCode,
            0);
  ASSERT_EQ(runProbe({"convert", latlong.string(), "--size", "32", "-o",
                      (work / "g_{face}.exr").string(), "-q"})
                .exitCode,
            0);
  fs::copy_file(work / "g_ny.exr", work / "f_ny.exr", fs::copy_options::overwrite_existing);
  expectRefused({"convert", (work / "f_{face}.exr").string(), "--to", "latlong", "-o",
                 (out / "b.exr").string()},
                "f_ny.exr", out.path());
  fs::remove(work / "g_pz.exr");
  expectRefused({"convert", (work / "g_{face}.exr").string(), "--to", "latlong", "-o",
                 (out / "c.exr").string()},
                "g_pz.exr: no such file", out.path());
  // A ball circle outside the image.
  expectRefused(
      {"convert", (probes() / "angular" / "rnl_probe.hdr").string(), "--from", "mirrorball",
       "--ball", "800,450,300", "--to", "latlong", "-o", (out / "d.exr").string()},
      "lies outside the 900 x 900 image", out.path());
  // A square image whose content does not decide.
  expectRefused({"convert", (probes() / "angular" / "rnl_probe.hdr").string(), "--to", "latlong",
                 "-o", (out / "e.exr").string()},
                "--from angular or --from mirrorball", out.path());
  // An output that cannot be written: nothing is left beside it either.
  expectRefused({"convert", latlong.string(), "-o", (out / "missing" / "f.ktx2").string()},
                "f.ktx2", out.path());
  // No output layout.
  expectRefused({"convert", latlong.string(), "-o", (out / "g.exr").string()}, "--to", out.path());
  // A corrupt input.
  test::writeBytes(work / "bad.exr", "not an exr at all");
  expectRefused(
      {"convert", (work / "bad.exr").string(), "--to", "latlong", "-o", (out / "h.exr").string()},
      "bad.exr", out.path());
}

TEST(ConvertCli, FacesAreWrittenAllOrNothing) {
  // cube_faces.cpp writes the six faces into a staging folder, then renames them into place in
  // the order px nx py ny pz nz. Here the last one cannot be placed: sky_nz.exr is a directory
  // (holding a file, so nothing can replace it). The command must fail naming that face and
  // leave none of the other five behind.
  test::TempDir dir;
  fs::create_directories(dir / "sky_nz.exr");
  test::writeBytes(dir / "sky_nz.exr" / "keep", "x");
  const fs::path latlong = probes() / "latlong" / "studio.exr";
  const auto r = runProbe(
      {"convert", latlong.string(), "--size", "16", "-o", (dir / "sky_{face}.exr").string()});
  EXPECT_EQ(r.exitCode, 1) << r.out << r.err;
  EXPECT_EQ(r.errLines().size(), 1u) << r.err;
  EXPECT_TRUE(contains(r.err, "sky_nz.exr")) << r.err;
  std::vector<std::string> left;
  for (const std::string& name : dir.entries())
    if (name != "sky_nz.exr") left.push_back(name);
  EXPECT_TRUE(left.empty()) << left.size() << " entries left behind, the first "
                            << (left.empty() ? "" : left[0]) << "; stderr: " << r.err;
  EXPECT_TRUE(fs::is_directory(dir / "sky_nz.exr")) << "the directory in the way is untouched";
  EXPECT_TRUE(fs::exists(dir / "sky_nz.exr" / "keep"));
  // The same six faces with nothing in the way are written whole.
  fs::remove_all(dir / "sky_nz.exr");
  ASSERT_EQ(runProbe({"convert", latlong.string(), "--size", "16", "-o",
                      (dir / "sky_{face}.exr").string(), "-q"})
                .exitCode,
            0);
  EXPECT_EQ(dir.entries().size(), 6u);
  for (const char* f : {"px", "nx", "py", "ny", "pz", "nz"})
    EXPECT_TRUE(fs::is_regular_file(dir / ("sky_" + std::string(f) + ".exr"))) << f;
}

TEST(ConvertCli, MirrorBallRimIsReportedAndRotationApplies) {
  // A direction-coloured sky (tests/support/analytic_env.h: each channel a different low-order
  // function of direction, no sun) as a mirror ball, converted to a lat-long turned by
  // yaw 30, pitch 20, roll 10 (all three, so a wrong order or a missing transpose shows).
  // directions.h: content seen in direction d is seen in R d after the rotation, so the output
  // at direction d must equal the unrotated environment read at R^T d.
  test::TempDir dir;
  test::AnalyticProbe sky;
  sky.withSun = false;
  const fs::path ball = dir.path() / "ball.exr", back = dir.path() / "back.exr";
  WriteOptions full;
  full.exrPixelType = PixelType::Float;
  writeImage(ball, test::renderLayout(sky, LayoutGeometry::of(Layout::MirrorBall, 512, 512)), full);
  // An ideal mirror (renderLayout): no reflectance to divide out (the default is steel's 0.6).
  const auto r = runProbe({"convert", ball.string(), "--from", "mirrorball", "--to", "latlong",
                           "--size", "256", "--float", "--rotate", "30,20,10", "--ball-reflectance",
                           "1", "-o", back.string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "mirror ball:")) << r.out;
  EXPECT_TRUE(contains(r.out, "151 degrees")) << r.out;

  const Image out = readImage(back);
  ASSERT_EQ(out.width, 256);
  ASSERT_EQ(out.height, 128);
  const Rotation rot = Rotation::fromYawPitchRoll(30, 20, 10);
  const Rotation inverse = rot.transposed();
  const LayoutGeometry g = LayoutGeometry::of(Layout::LatLong, out.width, out.height);
  // Compared where the source direction is more than 40 degrees from straight back (+Z): the
  // ball's last 29 degrees are filled from the ring at 151 degrees (reported above), so they
  // hold no true values; 40 leaves the filter footprint of the ring's neighbours out too.
  const double keep = std::cos((180.0 - 40.0) * 3.14159265358979 / 180);
  double worst = 0, worstUnrotated = 0;
  int wx = -1, wy = -1;
  long compared = 0;
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const Vec3 d = *pixelToDirection(g, x + 0.5, y + 0.5);
      const Vec3 s = inverse.apply(d);
      if (-s.z < keep) continue;  // angle from forward (-Z) beyond 140 degrees
      const auto want = sky(s), unrotated = sky(d);
      for (int k = 0; k < 3; ++k) {
        const double e = std::abs(out.at(x, y, k) - want[k]);
        if (e > worst) worst = e, wx = x, wy = y;
        worstUnrotated = std::max(worstUnrotated, std::abs(out.at(x, y, k) - unrotated[k]));
      }
      ++compared;
    }
  std::printf(
      "rotation 30,20,10: %ld texels compared, largest difference to the sky at R^T d %.5f (at "
      "%d,%d); "
      "to the sky at d (no rotation) %.3f\n",
      compared, worst, wx, wy, worstUnrotated);
  EXPECT_GT(compared, out.width * out.height / 2);
  // The sky's values lie in 0.4 .. 2 with gradients below 1 per radian; a mirror ball of
  // radius 256 px resolves 1/(256 cos(70 deg) / 2) = 0.023 rad at 140 degrees from forward, so
  // interpolating a low-order function there errs by well under 0.01. Measured: 0.0027.
  EXPECT_LT(worst, 0.01) << "rotated output differs from the unrotated sky read at R^T d by "
                         << worst << " at " << wx << "," << wy;
  // And the rotation is big enough to matter: read without it, the sky differs by far more.
  EXPECT_GT(worstUnrotated, 0.2) << worstUnrotated;
}

}  // namespace
}  // namespace probe
