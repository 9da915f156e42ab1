// `probe simulate` and `probe assemble` end to end: outputs, reports, and one clear error line
// with a non-zero exit and no output file for every bad bracket.
#include <gtest/gtest.h>

#include "probe/core/image_io.h"
#include "probe/core/stats.h"
#include "support/paths.h"
#include "support/run.h"
#include "support/synthetic.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

using test::runProbe;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

class AssembleCli : public ::testing::Test {
 protected:
  void SetUp() override {
    writeImage(dir / "scene.exr", test::renderLatLong(test::LobeEnvironment(3), 128));
    const auto r = runProbe({"simulate", (dir / "scene.exr").string(), "--response", "dorf:20",
                             "--crf", (test::sharedData() / "crf").string(), "--stops", "-2,0,2",
                             "--noise", "1", "--seed", "4", "-o", (dir / "bracket").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
  }
  test::TempDir dir;
};

TEST_F(AssembleCli, SimulateIsDeterministic) {
  const auto again = runProbe({"simulate", (dir / "scene.exr").string(), "--response", "dorf:20",
                               "--crf", (test::sharedData() / "crf").string(), "--stops", "-2,0,2",
                               "--noise", "1", "--seed", "4", "-o", (dir / "again").string()});
  ASSERT_EQ(again.exitCode, 0) << again.err;
  for (const char* f : {"0.png", "1.png", "2.png", "exposures.txt"})
    EXPECT_EQ(test::readBytes(dir / "bracket" / f), test::readBytes(dir / "again" / f)) << f;
  const auto bad = runProbe({"simulate", (dir / "scene.exr").string(), "--response", "dorf:999",
                             "--crf", (test::sharedData() / "crf").string(), "-o", (dir / "x").string()});
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_TRUE(contains(bad.err, "dorf:0 .. dorf:200")) << bad.err;
}

TEST_F(AssembleCli, AssemblesFromAListWithReportCurveAndPlot) {
  const auto r = runProbe({"assemble", "--list", (dir / "bracket/exposures.txt").string(), "-o",
                           (dir / "out.exr").string(), "--save-response", (dir / "r.csv").string(),
                           "--plot-response", (dir / "r.svg").string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "Debevec-Malik on Ceres")) << r.out;
  EXPECT_TRUE(contains(r.out, "knots per channel")) << r.out;
  EXPECT_TRUE(contains(r.out, "final cost")) << r.out;
  const Image merged = readImage(dir / "out.exr");
  EXPECT_EQ(merged.width, 128);
  const InvalidPixelCounts bad = countInvalidPixels(merged);
  EXPECT_EQ(bad.nan + bad.inf + bad.negative, 0u);
  EXPECT_EQ(test::readBytes(dir / "r.csv").rfind("z,r,g,b\n", 0), 0u);
  EXPECT_TRUE(contains(test::readBytes(dir / "r.svg"), "<svg"));

  // The saved curve, Robertson and linear all assemble too; --quiet prints nothing.
  for (const std::string& response : {(dir / "r.csv").string(), std::string("robertson"), std::string("linear")}) {
    const auto again = runProbe({"assemble", "--list", (dir / "bracket/exposures.txt").string(), "-o",
                                 (dir / "again.exr").string(), "--response", response, "--quiet"});
    EXPECT_EQ(again.exitCode, 0) << response << ": " << again.err;
    EXPECT_TRUE(again.out.empty()) << again.out;
  }
}

TEST_F(AssembleCli, TimesOnTheCommandLineAndAlignment) {
  const auto b = dir / "bracket";
  const auto r = runProbe({"assemble", (b / "0.png").string(), (b / "1.png").string(),
                           (b / "2.png").string(), "--times", "1/400,1/100,1/25", "--align", "-o",
                           (dir / "t.exr").string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "shifts")) << r.out;
  EXPECT_TRUE(contains(r.out, "1.png 0,0")) << "the middle exposure is the reference: " << r.out;
}

TEST_F(AssembleCli, BadBracketsGiveOneLineAndNoOutput) {
  const auto b = dir / "bracket";
  CodeImage small(16, 8, 3, 8);
  writeCodeImage(dir / "small.png", small);
  CodeImage black(128, 64, 3, 8);
  writeCodeImage(dir / "black0.png", black);
  writeCodeImage(dir / "black1.png", black);
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {{(b / "0.png").string(), "--times", "1/100"}, "at least 2 images"},
      {{(b / "0.png").string(), (dir / "small.png").string(), "--times", "1/100,1/50"}, "16 x 8"},
      {{(b / "0.png").string(), (b / "1.png").string(), "--times", "1/100,1/100"}, "same exposure"},
      {{(b / "0.png").string(), (b / "1.png").string(), "--times", "1/100,0"}, "not positive"},
      {{(b / "0.png").string(), (b / "1.png").string(), "--times", "1/100"}, "1 exposure times for 2 images"},
      {{(b / "0.png").string(), (dir / "missing.png").string(), "--times", "1/100,1/50"}, "missing.png"},
      {{(b / "0.png").string(), (b / "1.png").string()}, "no exposure time in its metadata"},
      {{(dir / "black0.png").string(), (dir / "black1.png").string(), "--times", "1/100,1/50"},
       "no pixel is well exposed"},
      {{"--list", (dir / "nolist.txt").string()}, "no such exposure list"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"assemble"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    args.push_back("-o");
    args.push_back((dir / "fail.exr").string());
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, 1) << c.expected << ": " << r.err;
    ASSERT_EQ(r.errLines().size(), 1u) << r.err;
    EXPECT_TRUE(contains(r.err, c.expected)) << "expected '" << c.expected << "' in: " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "fail.exr")) << "no output on failure";
  }
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".probe-tmp"), std::string::npos) << e.path();
}

TEST(AssembleMemorial, TheReadmeCommandsWork) {
  test::TempDir dir;
  const std::string list = (test::sharedData() / "memorial/exposures.txt").string();
  const auto plain = runProbe({"assemble", "--list", list, "-o", (dir / "m.exr").string()});
  ASSERT_EQ(plain.exitCode, 0) << plain.err;
  const auto aligned = runProbe({"assemble", "--list", list, "-o", (dir / "ma.exr").string(), "--align"});
  ASSERT_EQ(aligned.exitCode, 0) << aligned.err;
  EXPECT_TRUE(contains(aligned.out, "shifts")) << aligned.out;
  const Image m = readImage(dir / "m.exr");
  EXPECT_EQ(m.width, 512);
  EXPECT_EQ(m.height, 768);
  EXPECT_GT(luminanceStats(m).dynamicRangeStops, 12.0) << "Memorial spans well over 12 stops";
}

}  // namespace
}  // namespace probe
