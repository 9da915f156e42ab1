// A chrome ball end to end (issue 12): `probe simulate --chrome-ball` writes a bracket and its true
// circles, `probe convert --from mirrorball` finds the ball in each frame and says how well its rim
// supports it, and a photo with no ball is refused with one line naming --ball. `probe assemble
// --ball` takes the bracket cropped by hand (frames of different sizes) and writes a mirror ball
// whose circle `probe convert` reads from the file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "probe/ball/ball_attribute.h"
#include "probe/core/image_io.h"
#include "support/paths.h"
#include "support/run.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

namespace fs = std::filesystem;
using test::runProbe;

// Issue 12's targets: within 0.5 % of the radius and 1 pixel of the centre.
constexpr double kRadiusTol = 0.005;
constexpr double kCentreTolPx = 1.0;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// The true circles `probe simulate --chrome-ball` writes to ball.txt: per frame, its file name and
// circle.
struct TrueBall {
  std::string file;
  double cx = 0, cy = 0, r = 0;
};
std::vector<TrueBall> readBallTruth(const fs::path& path) {
  std::ifstream truth(path);
  std::vector<TrueBall> balls;
  std::string line;
  while (std::getline(truth, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    TrueBall b;
    EXPECT_TRUE(in >> b.file >> b.cx >> b.cy >> b.r) << line;
    balls.push_back(b);
  }
  return balls;
}

TEST(BallCli, SimulatedBallIsFoundInEveryFrame) {
  test::TempDir dir;
  const fs::path bracket = dir.path() / "ball";
  const std::string env = (test::sharedData() / "probes/latlong/studio.exr").string();
  const std::string bg = (test::sharedData() / "probes/latlong/city.exr").string();
  const auto sim = runProbe({"simulate",
                             env,
                             "--chrome-ball",
                             "--size",
                             "640x480",
                             "--distance",
                             "4",
                             "--focal",
                             "70",
                             "--ball-at",
                             "250.4,262.7",
                             "--clutter",
                             "20",
                             "--background",
                             bg,
                             "--jitter",
                             "3",
                             "--lamp",
                             "15",
                             "-o",
                             bracket.string()});
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  EXPECT_TRUE(contains(sim.out, "ball.txt")) << sim.out;
  int frames = 0;
  for (const TrueBall& t : readBallTruth(bracket / "ball.txt")) {
    const std::string& file = t.file;
    const double cx = t.cx, cy = t.cy, r = t.r;
    ++frames;
    const fs::path out = dir.path() / (file + ".exr");
    const auto conv = runProbe({"convert", (bracket / file).string(), "--from", "mirrorball",
                                "--to", "latlong", "-o", out.string()});
    ASSERT_EQ(conv.exitCode, 0) << conv.err;
    double fx = 0, fy = 0, fr = 0, support = 0;
    const std::size_t at = conv.out.find("; ball at ");
    ASSERT_NE(at, std::string::npos) << conv.out;
    ASSERT_EQ(
        std::sscanf(conv.out.c_str() + at, "; ball at %lf, %lf, radius %lf (edge support on %lf",
                    &fx, &fy, &fr, &support),
        4)
        << conv.out;
    std::printf("%s: true %.2f, %.2f, r %.2f; found %.1f, %.1f, r %.1f, support %.0f %%\n",
                file.c_str(), cx, cy, r, fx, fy, fr, support);
    // The report prints one decimal: 0.05 px of rounding on top of the tolerances.
    EXPECT_LT(std::abs(fr - r), kRadiusTol * r + 0.05) << file;
    EXPECT_LT(std::hypot(fx - cx, fy - cy), kCentreTolPx + 0.05) << file;
    EXPECT_GE(support, 60) << file;
    EXPECT_TRUE(fs::exists(out));
  }
  EXPECT_EQ(frames, 3);
}

// Issue 26: a square crop is a hint, not a measurement. The living room's 147 x 147 crop of its
// ball (the rim 1 px from three edges, the glass at the bottom): `probe convert --from mirrorball`
// searches it and finds the measured circle (73.6, 73.7, r 72.3 in probe's pixel convention),
// where the inscribed circle would be 1.7 % too large.
TEST(BallCli, ASquareCropIsSearchedNotTakenAsItsInscribedCircle) {
  test::TempDir dir;
  const auto photo = test::sharedData() / "real-balls/olapietka-livingroom/rec1.jpg";
  const auto conv = runProbe({"convert", photo.string(), "--from", "mirrorball", "--to", "latlong",
                              "-o", (dir.path() / "rec1.exr").string()});
  ASSERT_EQ(conv.exitCode, 0) << conv.err;
  double fx = 0, fy = 0, fr = 0;
  const std::size_t at = conv.out.find("; ball at ");
  ASSERT_NE(at, std::string::npos) << conv.out;
  ASSERT_EQ(std::sscanf(conv.out.c_str() + at, "; ball at %lf, %lf, radius %lf", &fx, &fy, &fr), 3)
      << conv.out;
  std::printf("rec1.jpg: found %.1f, %.1f, r %.1f\n", fx, fy, fr);
  EXPECT_LE(std::abs(fr - 72.3), 0.015 * 72.3 + 0.05) << conv.out;
  EXPECT_LE(std::hypot(fx - 73.6, fy - 73.7), 4.05) << conv.out;
}

TEST(BallCli, APhotoWithNoBallIsRefusedWithOneLine) {
  test::TempDir dir;
  const fs::path bracket = dir.path() / "speck";
  const std::string env = (test::sharedData() / "probes/latlong/lobby.exr").string();
  // A ball a thousand diameters away is a speck: the photo holds only clutter.
  const auto sim = runProbe({"simulate", env, "--chrome-ball", "--size", "480x360", "--distance",
                             "1000", "--clutter", "30", "-o", bracket.string()});
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  const fs::path out = dir.path() / "out";
  fs::create_directory(out);
  const auto r = runProbe({"convert", (bracket / "1.png").string(), "--from", "mirrorball", "--to",
                           "latlong", "-o", (out / "env.exr").string()});
  EXPECT_EQ(r.exitCode, 1) << r.out;
  ASSERT_EQ(r.errLines().size(), 1u) << r.err;
  EXPECT_TRUE(contains(r.err, "--ball cx,cy,r")) << r.err;
  std::printf("refused: %s", r.err.c_str());
  EXPECT_TRUE(fs::is_empty(out)) << "no partial output";
}

TEST(BallCli, BadChromeBallOptionsGetOneLine) {
  test::TempDir dir;
  const std::string env = (test::sharedData() / "probes/latlong/lobby.exr").string();
  for (const std::vector<std::string>& extra : {std::vector<std::string>{"--size", "12by9"},
                                                {"--crop", "1,2,3"},
                                                {"--distance", "0.2"},
                                                {"--reflectance", "1.5"}}) {
    std::vector<std::string> args = {"simulate", env, "--chrome-ball", "-o",
                                     (dir.path() / "x").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, 1) << extra[0] << ": " << r.err;
    EXPECT_EQ(r.errLines().size(), 1u) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "x" / "exposures.txt")) << extra[0];
  }
}

// Simulates a 3-frame ball bracket (the ball moved up to 3 px per frame), each frame cropped to
// its ball by hand (`--hand-crop`: other margins each time), so frames of different sizes.
struct HandCropped {
  std::vector<std::string> files;
  std::vector<double> radii;  // the true radius per frame
};
HandCropped handCroppedBracket(const fs::path& folder) {
  const std::string env = (test::sharedData() / "probes/latlong/studio.exr").string();
  const auto sim =
      runProbe({"simulate", env, "--chrome-ball", "--size", "560x440", "--distance", "4", "--focal",
                "60", "--ball-at", "281.3,222.6", "--clutter", "10", "--jitter", "3", "--hand-crop",
                "10", "-o", (folder / "sim").string()});
  EXPECT_EQ(sim.exitCode, 0) << sim.err;
  HandCropped out;
  for (const TrueBall& t : readBallTruth(folder / "sim" / "ball.txt")) {
    out.files.push_back((folder / "sim" / t.file).string());
    out.radii.push_back(t.r);
  }
  EXPECT_EQ(out.files.size(), 3u);
  return out;
}

TEST(BallCli, HandCroppedBracketAssemblesToABallThatConvertReads) {
  test::TempDir dir;
  const HandCropped bracket = handCroppedBracket(dir.path());
  ASSERT_EQ(bracket.files.size(), 3u);
  const std::string out = (dir.path() / "ball.exr").string();
  // --ball first: its optional value must not swallow the first image.
  std::vector<std::string> args = {"assemble", "--ball"};
  args.insert(args.end(), bracket.files.begin(), bracket.files.end());
  for (const char* a : {"--times", "1/400,1/100,1/25", "-o", out.c_str()}) args.push_back(a);
  const auto r = runProbe(args);
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  std::printf("%s", r.out.c_str());
  EXPECT_TRUE(contains(r.out, "rim support")) << r.out;
  // Without --ball, frames of different sizes are refused as before.
  args.erase(args.begin() + 1);
  args.back() = (dir.path() / "plain.exr").string();
  const auto plain = runProbe(args);
  EXPECT_EQ(plain.exitCode, 1);
  EXPECT_FALSE(fs::exists(args.back()));

  const Image ball = readImage(out);
  ASSERT_EQ(ball.width, ball.height);
  const auto text = ball.attributes.string(kBallAttribute);
  ASSERT_TRUE(text) << "no " << kBallAttribute << " attribute";
  const auto circle = parseBallAttribute(*text);
  ASSERT_TRUE(circle) << *text;
  // The square is the ball's diameter: its inscribed circle, at the true radius (all frames share
  // it).
  EXPECT_NEAR(circle->radius, bracket.radii[0], kRadiusTol * bracket.radii[0]) << *text;
  EXPECT_NEAR(circle->cx, 0.5 * ball.width, kCentreTolPx) << *text;
  EXPECT_NEAR(circle->cy, 0.5 * ball.height, kCentreTolPx) << *text;

  const auto conv = runProbe({"convert", out, "--from", "mirrorball", "--to", "latlong", "-o",
                              (dir.path() / "env.exr").string()});
  ASSERT_EQ(conv.exitCode, 0) << conv.err;
  EXPECT_TRUE(contains(conv.out, "ball circle from the file's probe:ball attribute")) << conv.out;
  // Layout detection takes the attribute too: a square is otherwise angular or mirror ball.
  const auto detected =
      runProbe({"convert", out, "--to", "latlong", "-o", (dir.path() / "env2.exr").string()});
  ASSERT_EQ(detected.exitCode, 0) << detected.err;
  EXPECT_TRUE(contains(detected.out, "mirrorball")) << detected.out;
}

TEST(BallCli, AssembleRefusesAFrameWithNoBallNamingIt) {
  test::TempDir dir;
  HandCropped bracket = handCroppedBracket(dir.path());
  ASSERT_EQ(bracket.files.size(), 3u);
  // The second frame, cropped to a corner of clutter: no ball in it.
  const CodeImage full = readCodeImage(bracket.files[1]);
  CodeImage corner(60, 60, full.channels, full.bitsPerSample);
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 60; ++x)
      for (int c = 0; c < full.channels; ++c)
        corner.codes[(static_cast<std::size_t>(y) * 60 + x) * full.channels + c] = full.at(x, y, c);
  const std::string empty = (dir.path() / "corner.png").string();
  writeCodeImage(empty, corner);
  const std::string out = (dir.path() / "ball.exr").string();
  const auto r = runProbe({"assemble", bracket.files[0], empty, bracket.files[2], "--times",
                           "1/400,1/100,1/25", "--ball", "-o", out});
  EXPECT_EQ(r.exitCode, 1) << r.out;
  ASSERT_EQ(r.errLines().size(), 1u) << r.err;
  EXPECT_TRUE(contains(r.err, "corner.png")) << r.err;
  EXPECT_TRUE(contains(r.err, "--ball cx,cy,r")) << r.err;
  std::printf("refused: %s", r.err.c_str());
  EXPECT_FALSE(fs::exists(out)) << "no partial output";
}

}  // namespace
}  // namespace probe
