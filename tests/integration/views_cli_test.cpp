// `probe convert A B --views`: two photos of a mirror ball merged into one environment, from the
// command line, and what it refuses.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "probe/core/image_io.h"
#include "support/paths.h"
#include "support/run.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

using test::runProbe;
using test::TempDir;

// Views of one environment made with --rotate Y,0,0 --to mirrorball merge back into it, with the
// yaws given (refined) or found; the report names each view's yaw.
TEST(ViewsCli, ViewsMadeByRotatingMergeBackIntoTheEnvironment) {
  TempDir dir;
  const std::string env = (dir / "env.exr").string(), a = (dir / "a.exr").string(),
                    b = (dir / "b.exr").string();
  const std::string city = (test::sharedData() / "probes/latlong/city.exr").string();
  ASSERT_EQ(
      runProbe({"convert", city, "--to", "latlong", "--size", "512", "-o", env, "-q"}).exitCode, 0);
  ASSERT_EQ(runProbe({"convert", env, "--to", "mirrorball", "-o", a, "-q"}).exitCode, 0);
  ASSERT_EQ(runProbe({"convert", env, "--rotate", "90,0,0", "--to", "mirrorball", "-o", b, "-q"})
                .exitCode,
            0);
  for (const bool given : {true, false}) {
    const std::string out = (dir / (given ? "given.exr" : "found.exr")).string();
    std::vector<std::string> args = {"convert", a,     b,    "--to", "latlong",
                                     "--size",  "512", "-o", out};
    if (given) args.insert(args.end(), {"--views", "0,90"});
    const auto r = runProbe(args);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find("2 views of a mirror ball"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(given ? "yaw given 90, refined" : "(estimated"), std::string::npos)
        << r.out;
    const Image merged = readImage(out), truth = readImage(env);
    ASSERT_EQ(merged.width, truth.width);
    double num = 0, den = 0;
    for (std::size_t i = 0; i < truth.pixels.size(); i += truth.channels)
      for (int c = 0; c < 3; ++c) {
        const double d =
            merged.pixels[i / truth.channels * merged.channels + c] - truth.pixels[i + c];
        num += d * d;
        den += truth.pixels[i + c] * truth.pixels[i + c];
      }
    // Two resamplings (lat-long -> ball -> lat-long) of a 512-wide probe: a few percent, mostly
    // at the sun; a yaw off by a degree doubles it.
    const double rel = std::sqrt(num / den);
    std::printf("%s: relative RMS %.4f\n", given ? "yaws given" : "yaws found", rel);
    EXPECT_LT(rel, 0.1);
  }
}

TEST(ViewsCli, RefusesWhatIsNotTwoViewsOfABall) {
  TempDir dir;
  const std::string env = (dir / "env.exr").string(), a = (dir / "a.exr").string();
  const std::string city = (test::sharedData() / "probes/latlong/city.exr").string();
  ASSERT_EQ(
      runProbe({"convert", city, "--to", "latlong", "--size", "128", "-o", env, "-q"}).exitCode, 0);
  ASSERT_EQ(runProbe({"convert", env, "--to", "mirrorball", "-o", a, "-q"}).exitCode, 0);
  const std::string out = (dir / "out.exr").string();
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const std::vector<Case> cases = {
      {{"convert", a, a, "--views", "0", "-o", out}, "--views"},
      {{"convert", a, env, "-o", out}, "env.exr"},
      {{"convert", a, "--views", "0,90", "-o", out}, "--views"},
      {{"convert", a, a, "--view-mask", "120", "-o", out}, "--view-mask"},
  };
  for (const Case& c : cases) {
    const auto r = runProbe(c.args);
    EXPECT_EQ(r.exitCode, 1) << c.says;
    ASSERT_EQ(r.errLines().size(), 1u) << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << "no output for a refused merge";
  }
}

}  // namespace
}  // namespace probe
