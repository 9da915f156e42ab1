// A chrome ball end to end (issue 12): `probe simulate --chrome-ball` writes a bracket and its true
// circles, `probe convert --from mirrorball` finds the ball in each frame and says how well its rim
// supports it, and a photo with no ball is refused with one line naming --ball.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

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

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(BallCli, SimulatedBallIsFoundInEveryFrame) {
  test::TempDir dir;
  const fs::path bracket = dir.path() / "ball";
  const std::string env = (test::sharedData() / "probes/latlong/studio.exr").string();
  const std::string bg = (test::sharedData() / "probes/latlong/city.exr").string();
  const auto sim = runProbe({"simulate", env, "--chrome-ball", "--size", "640x480", "--distance", "4", "--focal",
                             "70", "--ball-at", "250.4,262.7", "--clutter", "20", "--background", bg, "--jitter",
                             "3", "--lamp", "15", "-o", bracket.string()});
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  EXPECT_TRUE(contains(sim.out, "ball.txt")) << sim.out;
  std::ifstream truth(bracket / "ball.txt");
  std::string line;
  int frames = 0;
  while (std::getline(truth, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string file;
    double cx, cy, r;
    ASSERT_TRUE(in >> file >> cx >> cy >> r) << line;
    ++frames;
    const fs::path out = dir.path() / (file + ".exr");
    const auto conv = runProbe({"convert", (bracket / file).string(), "--from", "mirrorball", "--to", "latlong",
                                "-o", out.string()});
    ASSERT_EQ(conv.exitCode, 0) << conv.err;
    double fx = 0, fy = 0, fr = 0, support = 0;
    const std::size_t at = conv.out.find("; ball at ");
    ASSERT_NE(at, std::string::npos) << conv.out;
    ASSERT_EQ(std::sscanf(conv.out.c_str() + at, "; ball at %lf, %lf, radius %lf (edge support on %lf", &fx, &fy,
                          &fr, &support),
              4)
        << conv.out;
    std::printf("%s: true %.2f, %.2f, r %.2f; found %.1f, %.1f, r %.1f, support %.0f %%\n", file.c_str(), cx, cy, r,
                fx, fy, fr, support);
    // The report prints one decimal: 0.05 px of rounding on top of the tolerances.
    EXPECT_LT(std::abs(fr - r), kRadiusTol * r + 0.05) << file;
    EXPECT_LT(std::hypot(fx - cx, fy - cy), kCentreTolPx + 0.05) << file;
    EXPECT_GE(support, 60) << file;
    EXPECT_TRUE(fs::exists(out));
  }
  EXPECT_EQ(frames, 3);
}

TEST(BallCli, APhotoWithNoBallIsRefusedWithOneLine) {
  test::TempDir dir;
  const fs::path bracket = dir.path() / "speck";
  const std::string env = (test::sharedData() / "probes/latlong/lobby.exr").string();
  // A ball a thousand diameters away is a speck: the photo holds only clutter.
  const auto sim = runProbe({"simulate", env, "--chrome-ball", "--size", "480x360", "--distance", "1000",
                             "--clutter", "30", "-o", bracket.string()});
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  const fs::path out = dir.path() / "out";
  fs::create_directory(out);
  const auto r = runProbe({"convert", (bracket / "1.png").string(), "--from", "mirrorball", "--to", "latlong", "-o",
                           (out / "env.exr").string()});
  EXPECT_EQ(r.exitCode, 1) << r.out;
  ASSERT_EQ(r.errLines().size(), 1u) << r.err;
  EXPECT_TRUE(contains(r.err, "--ball cx,cy,r")) << r.err;
  std::printf("refused: %s", r.err.c_str());
  EXPECT_TRUE(fs::is_empty(out)) << "no partial output";
}

TEST(BallCli, BadChromeBallOptionsGetOneLine) {
  test::TempDir dir;
  const std::string env = (test::sharedData() / "probes/latlong/lobby.exr").string();
  for (const std::vector<std::string>& extra :
       {std::vector<std::string>{"--size", "12by9"}, {"--crop", "1,2,3"}, {"--distance", "0.2"},
        {"--reflectance", "1.5"}}) {
    std::vector<std::string> args = {"simulate", env, "--chrome-ball", "-o", (dir.path() / "x").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, 1) << extra[0] << ": " << r.err;
    EXPECT_EQ(r.errLines().size(), 1u) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "x" / "exposures.txt")) << extra[0];
  }
}

}  // namespace
}  // namespace probe
