// `probe convert --from mirrorball` with the camera model (issue 12): a chrome ball rendered by the
// simulator (renderChromeBall, the engine of `probe simulate --chrome-ball`, here as its radiance
// so the truth keeps its level) 4 diameters from the camera, unwrapped with --ball-distance 4 and
// without; the truth is the probe itself (the ball's reflectance divided out). Bad values are
// refused with one line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "probe/core/image_io.h"
#include "probe/layout/directions.h"
#include "probe/simulate/simulate.h"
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

struct Error2 {
  double relativeRms = 0;  // solid-angle weighted, over R, G, B
  double level = 0;        // the output's weighted mean over the truth's
};

// Out to 140 degrees from forward: beyond, the ball's rim is clamped (from 151) or hidden.
Error2 compare(const Image& out, const Image& truth) {
  const LayoutGeometry g = LayoutGeometry::of(Layout::LatLong, out.width, out.height);
  const double keep = std::cos(140 * std::numbers::pi / 180);
  double e2 = 0, t2 = 0, so = 0, st = 0;
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const Vec3 d = *pixelToDirection(g, x + 0.5, y + 0.5);
      if (-d.z < keep) continue;
      const double w = solidAnglePerPixel(g, x + 0.5, y + 0.5);
      for (int k = 0; k < 3; ++k) {
        const double o = out.at(x, y, k), t = truth.at(x, y, k);
        e2 += w * (o - t) * (o - t);
        t2 += w * t * t;
        so += w * o;
        st += w * t;
      }
    }
  return {std::sqrt(e2 / t2), so / st};
}

class BallCameraCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path env = test::sharedData() / "probes/latlong/studio.exr";
    // The truth at the output's size, through the same resampler.
    const auto t = runProbe({"convert", env.string(), "--to", "latlong", "--size", "256", "--float",
                             "-o", (dir.path() / "truth.exr").string()});
    ASSERT_EQ(t.exitCode, 0) << t.err;
    truth = readImage(dir.path() / "truth.exr");
    ChromeBallOptions o;
    o.width = o.height = 720;
    o.distance = 4;
    o.focalPixels = 2400;
    o.reflectance = 0.6;
    o.photographer = false;  // the truth is the probe alone
    o.supersample = 3;
    const ChromeBallFrame frame = renderChromeBall(readImage(env), o);
    WriteOptions full;
    full.exrPixelType = PixelType::Float;
    writeImage(ball, frame.radiance, full);
    char text[96];
    std::snprintf(text, sizeof text, "%.6f,%.6f,%.6f", frame.circle.cx, frame.circle.cy,
                  frame.circle.radius);
    circle = text;
  }
  test::TempDir dir;
  fs::path ball = dir.path() / "ball.exr";
  std::string circle;
  Image truth;

  Error2 unwrap(const std::vector<std::string>& extra, std::string* report = nullptr) {
    const fs::path out = dir.path() / "out.exr";
    std::vector<std::string> args = {"convert", ball.string(), "--from",    "mirrorball", "--ball",
                                     circle,    "--to",        "latlong",   "--size",     "256",
                                     "--float", "-o",          out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, 0) << r.err;
    if (report) *report = r.out;
    return compare(readImage(out), truth);
  }
};

TEST_F(BallCameraCli, BallDistanceUnwrapsCloserToTheProbe) {
  std::string perspReport, orthoReport, zeroReport;
  const Error2 persp = unwrap({"--ball-distance", "4"}, &perspReport);
  const Error2 ortho = unwrap({}, &orthoReport);
  const Error2 zero = unwrap({"--ball-distance", "0"}, &zeroReport);
  EXPECT_EQ(zero.relativeRms, ortho.relativeRms);  // 0 says orthographic: the same map
  EXPECT_TRUE(contains(zeroReport, "mirror ball: orthographic (--ball-distance 0)")) << zeroReport;
  std::printf(
      "4 diameters: relative RMS %.4f with --ball-distance 4, %.4f orthographic; level %.4f / "
      "%.4f\n",
      persp.relativeRms, ortho.relativeRms, persp.level, ortho.level);
  EXPECT_TRUE(contains(perspReport, "mirror ball: perspective, camera at 4.0 ball diameters"))
      << perspReport;
  EXPECT_TRUE(
      contains(orthoReport, "mirror ball: orthographic (no distance given: --ball-distance)"))
      << orthoReport;
  EXPECT_TRUE(contains(perspReport, "reflectance 0.60 divided out")) << perspReport;
  // The orthographic unwrap puts the rim's content degrees away: a studio's lamps' edges show it.
  EXPECT_LT(persp.relativeRms, 0.5 * ortho.relativeRms);
  // Left: the two bilinear resamplings and the rim's 4x coarser sampling.
  EXPECT_LT(persp.relativeRms, 0.1);
}

TEST_F(BallCameraCli, ReflectanceIsDividedOut) {
  const Error2 divided = unwrap({"--ball-distance", "4"});
  const Error2 raw = unwrap({"--ball-distance", "4", "--ball-reflectance", "1"});
  std::printf("level against the probe: %.4f with the default 0.6 divided out, %.4f with none\n",
              divided.level, raw.level);
  // The simulated ball's reflectance is flat (0.6 at every angle); the correction is Schlick's,
  // which rises towards the rim (by 2 % at 60 degrees of incidence, 8 % at 70, i.e. 120 and 140
  // degrees from forward): weighted by solid angle that leaves the level about 1 % low.
  EXPECT_NEAR(divided.level, 1.0, 0.03);  // measured 0.992
  EXPECT_NEAR(raw.level, 0.6, 0.02);      // measured 0.598
}

TEST_F(BallCameraCli, DistanceFromExifFocalLength) {
  // The same photo saying its 35 mm equivalent focal length: 2400 px over the 720 x 720 frame's
  // diagonal is 102 mm over the 36 x 24 mm frame's.
  Image photo = readImage(ball);
  photo.attributes.set(
      "Exif:FocalLengthIn35mmFilm",
      static_cast<float>(2400 * std::hypot(36.0, 24.0) / std::hypot(720.0, 720.0)));
  WriteOptions keep;
  keep.exrPixelType = PixelType::Float;
  keep.keepAttributes = true;
  writeImage(ball, photo, keep);
  std::string report;
  const Error2 exif = unwrap({}, &report);
  const Error2 given = unwrap({"--ball-distance", "4"});
  EXPECT_TRUE(
      contains(report,
               "mirror ball: perspective, camera at 4.0 ball diameters (from EXIF focal length 102 "
               "mm, 35 mm equivalent)"))
      << report;
  EXPECT_NEAR(exif.relativeRms, given.relativeRms, 1e-3);  // the same map to float rounding
}

TEST(BallCameraCliRefusal, BadValuesAreOneLine) {
  test::TempDir dir;
  const fs::path out = dir.path() / "out";
  fs::create_directory(out);
  const std::string env = (test::sharedData() / "probes/latlong/studio.exr").string();
  const std::string target = (out / "ball.exr").string();
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"--ball-distance", "0.3"},
                                              {"--ball-distance", "-2"},
                                              {"--ball-reflectance", "0"},
                                              {"--ball-reflectance", "1.5"}}) {
    std::vector<std::string> args = {"convert", env, "--to", "mirrorball", "-o", target};
    args.insert(args.end(), bad.begin(), bad.end());
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, 1) << bad[0] << " " << bad[1] << ": " << r.err;
    ASSERT_EQ(r.errLines().size(), 1u) << r.err;
    EXPECT_TRUE(contains(r.err, bad[0])) << r.err;
    for (const auto& entry : fs::directory_iterator(out))
      ADD_FAILURE() << "left behind: " << entry.path();
  }
  // Neither side a mirror ball.
  const auto r =
      runProbe({"convert", env, "--to", "angular", "--ball-distance", "4", "-o", target});
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_EQ(r.errLines().size(), 1u) << r.err;
  EXPECT_TRUE(contains(r.err, "for mirror balls")) << r.err;
  for (const auto& entry : fs::directory_iterator(out))
    ADD_FAILURE() << "left behind: " << entry.path();
}

// A mirror ball probe writes is an ideal mirror seen from the distance it was written for, and
// says so (probe:ballReflectance, probe:ballDistance): read back with no options it comes back at
// the source's level and directions (the 0.6 of a photographed steel ball is not divided out).
// Measured: level 1.000 and relative RMS 0.013 at both (the lat-long resampled twice through
// the ball); divided by 0.6 the level would be 1.67.
TEST(BallCameraFile, AWrittenBallReadsBackAsItWasWritten) {
  test::TempDir dir;
  const fs::path env = test::sharedData() / "probes/latlong/city.exr";
  const auto t = runProbe({"convert", env.string(), "--to", "latlong", "--size", "256", "--float",
                           "-o", (dir.path() / "truth.exr").string()});
  ASSERT_EQ(t.exitCode, 0) << t.err;
  const Image truth = readImage(dir.path() / "truth.exr");
  for (const char* distance : {"0", "4"}) {
    const fs::path ball = dir.path() / (std::string("ball") + distance + ".exr");
    const fs::path back = dir.path() / (std::string("back") + distance + ".exr");
    const auto w = runProbe({"convert", env.string(), "--to", "mirrorball", "--size", "1024",
                             "--float", "--ball-distance", distance, "-o", ball.string()});
    ASSERT_EQ(w.exitCode, 0) << w.err;
    const auto r = runProbe({"convert", ball.string(), "--to", "latlong", "--size", "256",
                             "--float", "-o", back.string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_TRUE(contains(r.out, "the file's probe:ballReflectance")) << r.out;
    EXPECT_TRUE(
        contains(r.out, std::string(distance) == "0"
                            ? "orthographic (the file's probe:ballDistance)"
                            : "camera at 4.0 ball diameters (the file's probe:ballDistance)"))
        << r.out;
    const Error2 e = compare(readImage(back), truth);
    std::printf("written at distance %s: level %.4f, relative RMS %.4f\n", distance, e.level,
                e.relativeRms);
    EXPECT_NEAR(e.level, 1.0, 0.02) << distance;
    EXPECT_LT(e.relativeRms, 0.15) << distance;
  }
  // A photograph of a ball (no attribute) still gets the steel's 0.6 divided out, and the options
  // override the file.
  const auto o =
      runProbe({"convert", (dir.path() / "ball4.exr").string(), "--ball-reflectance", "0.5", "--to",
                "latlong", "--size", "256", "-o", (dir.path() / "o.exr").string()});
  ASSERT_EQ(o.exitCode, 0) << o.err;
  EXPECT_TRUE(contains(o.out, "reflectance 0.50 divided out")) << o.out;
}

}  // namespace
}  // namespace probe
