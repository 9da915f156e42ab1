// `probe simulate` and `probe assemble` end to end: outputs, reports, and one clear error line
// with a non-zero exit and no output file for every bad bracket.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "probe/assemble/align.h"
#include "probe/assemble/bracket.h"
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

// The "frame" lines of `probe assemble --align`: "  frame      a.png shift 1.02,-2.00 px, ...";
// the shift (x, y) of each named file in the order given, or an empty list when one is missing.
std::vector<std::array<double, 2>> reportedShifts(const std::string& out,
                                                  const std::vector<std::string>& names) {
  std::vector<std::array<double, 2>> shifts;
  for (const std::string& name : names) {
    const std::string key = "  frame      " + name + " shift ";
    const std::size_t at = out.find(key);
    if (at == std::string::npos) return {};
    std::array<double, 2> s{};
    if (std::sscanf(out.c_str() + at + key.size(), "%lf,%lf", &s[0], &s[1]) != 2) return {};
    shifts.push_back(s);
  }
  return shifts;
}

// The response fit's residual over the noise, from the report's "fit" line ("...; 3.7x)"); -1
// when missing.
double fitResidualOverNoise(const std::string& out) {
  const std::size_t line = out.find("  fit ");
  if (line == std::string::npos) return -1;
  const std::size_t end = out.find("x)", line);
  const std::size_t start = out.rfind(' ', end);
  return end == std::string::npos ? -1 : std::atof(out.substr(start + 1, end - start - 1).c_str());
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
  const auto bad =
      runProbe({"simulate", (dir / "scene.exr").string(), "--response", "dorf:999", "--crf",
                (test::sharedData() / "crf").string(), "-o", (dir / "x").string()});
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
  EXPECT_TRUE(contains(r.out, "  times      consistent with the images")) << r.out;
  const Image merged = readImage(dir / "out.exr");
  EXPECT_EQ(merged.width, 128);
  const InvalidPixelCounts bad = countInvalidPixels(merged);
  EXPECT_EQ(bad.nan + bad.inf + bad.negative, 0u);
  EXPECT_EQ(test::readBytes(dir / "r.csv").rfind("z,r,g,b\n", 0), 0u);
  EXPECT_TRUE(contains(test::readBytes(dir / "r.svg"), "<svg"));

  // The saved curve, Robertson and linear all assemble too; --quiet prints nothing.
  for (const std::string& response :
       {(dir / "r.csv").string(), std::string("robertson"), std::string("linear")}) {
    const auto again =
        runProbe({"assemble", "--list", (dir / "bracket/exposures.txt").string(), "-o",
                  (dir / "again.exr").string(), "--response", response, "--quiet"});
    EXPECT_EQ(again.exitCode, 0) << response << ": " << again.err;
    EXPECT_TRUE(again.out.empty()) << again.out;
  }
}

TEST_F(AssembleCli, TimesOnTheCommandLineAndAlignment) {
  const auto b = dir / "bracket";
  const auto r =
      runProbe({"assemble", (b / "0.png").string(), (b / "1.png").string(), (b / "2.png").string(),
                "--times", "1/400,1/100,1/25", "--align", "-o", (dir / "t.exr").string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  // The three frames are one rendered scene photographed three times (no motion): every shift is
  // 0,0, the middle exposure's by definition, the others because nothing moved, within a tenth of
  // a pixel. This 128 x 64 scene of smooth lobes is the hard case for choosing a model: the
  // darkest frame's lobes, seen through a different part of the camera curve, fit a homography
  // with a 0.3 degree roll better than the translation on held-out pixels too (0.35 px at the
  // frame's sides); allowed up to 0.5 degree and 0.5 % of scale, i.e. under 0.6 px anywhere.
  const auto shifts = reportedShifts(r.out, {"0.png", "1.png", "2.png"});
  ASSERT_EQ(shifts.size(), 3u) << r.out;
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_NEAR(shifts[j][0], 0, 0.1) << j << ".png: " << r.out;
    EXPECT_NEAR(shifts[j][1], 0, 0.1) << j << ".png: " << r.out;
    const std::size_t at = r.out.find("  frame      " + std::to_string(j) + ".png shift ");
    ASSERT_NE(at, std::string::npos) << r.out;
    double degrees = 1e9, scale = 1e9;
    ASSERT_EQ(std::sscanf(r.out.c_str() + r.out.find("rotation ", at),
                          "rotation %lf deg, scale %lf", &degrees, &scale),
              2)
        << r.out;
    EXPECT_LE(std::abs(degrees), 0.5) << j << ".png: " << r.out;
    EXPECT_NEAR(scale, 1.0, 0.005) << j << ".png: " << r.out;
  }
}

TEST(AssembleAlign, FindsTheKnownShiftsOfCroppedMemorialFrames) {
  // Five real Memorial frames, each cropped from its own window of the (registered) original,
  // so frame j shows the scene moved by a known offset against the middle one. A frame cropped
  // at (x0 + ox, y0 + oy) needs out(x, y) = in(x - dx, y - dy) (align.h's applyShifts) with
  // dx = ox, dy = oy to line up with the middle frame cropped at (x0, y0).
  // Allowed: +-1 px. The bitmaps of different exposures of film put their median edges at
  // slightly different places (a different code threshold in each frame, grain), and the
  // authors registered the original frames to about a pixel: on the uncropped frames the
  // alignment reports 0,0 or one pixel (0,1 / -1,0), so the measured shift can differ from the
  // crop offset by one pixel but no more.
  test::TempDir dir;
  const auto data = test::sharedData() / "memorial";
  const std::vector<std::string> frames = {"memorial0065.png", "memorial0067.png",
                                           "memorial0069.png", "memorial0071.png",
                                           "memorial0073.png"};
  const std::vector<std::string> seconds = {"2", "1/2", "1/8", "1/32", "1/128"};
  const int offsets[5][2] = {{6, -4}, {-3, 5}, {0, 0}, {9, 2}, {-5, -8}};
  const int x0 = 16, y0 = 24, w = 480, h = 720;
  std::string list;
  std::vector<std::string> names;
  for (std::size_t j = 0; j < frames.size(); ++j) {
    const CodeImage full = readCodeImage(data / frames[j]);
    ASSERT_EQ(full.width, 512);
    ASSERT_EQ(full.height, 768);
    CodeImage crop(w, h, full.channels, full.bitsPerSample);
    std::size_t blue = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const uint16_t* p = full.pixel(x + x0 + offsets[j][0], y + y0 + offsets[j][1]);
        std::copy(p, p + full.channels, crop.pixel(x, y));
        blue += p[0] == 0 && p[1] == 0 && p[2] == 255;
      }
    EXPECT_EQ(blue, 0u) << frames[j] << ": the crop must stay clear of the pure-blue border";
    names.push_back("c" + std::to_string(j) + ".png");
    writeCodeImage(dir / names.back(), crop);
    list += names.back() + " " + seconds[j] + "\n";
  }
  test::writeBytes(dir / "list.txt", list);
  const auto r = runProbe({"assemble", "--list", (dir / "list.txt").string(), "--align", "-o",
                           (dir / "a.exr").string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto shifts = reportedShifts(r.out, names);
  ASSERT_EQ(shifts.size(), frames.size()) << r.out;
  for (std::size_t j = 0; j < frames.size(); ++j) {
    EXPECT_NEAR(shifts[j][0], offsets[j][0], 1) << names[j] << " dx; " << r.out;
    EXPECT_NEAR(shifts[j][1], offsets[j][1], 1) << names[j] << " dy; " << r.out;
  }
  EXPECT_EQ(shifts[2][0], 0.0) << "the middle exposure is the reference";
  EXPECT_EQ(shifts[2][1], 0.0) << "the middle exposure is the reference";
  EXPECT_FALSE(contains(r.out, "too little structure")) << r.out;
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
      {{(b / "0.png").string(), (b / "1.png").string(), "--times", "1/100"},
       "1 exposure times for 2 images"},
      {{(b / "0.png").string(), (dir / "missing.png").string(), "--times", "1/100,1/50"},
       "missing.png"},
      {{(b / "0.png").string(), (b / "1.png").string()}, "no exposure time in its metadata"},
      {{(dir / "black0.png").string(), (dir / "black1.png").string(), "--times", "1/100,1/50"},
       "no pixel is well exposed"},
      {{"--list", (dir / "nolist.txt").string()}, "no such exposure list"},
      // An inverted list: the longest time on the darkest frame.
      {{(b / "0.png").string(), (b / "1.png").string(), (b / "2.png").string(), "--times",
        "1/25,1/100,1/400"},
       "exposure times contradict the images: 2.png (1/400 s) is brighter than 1.png (1/100 s): "
       "fix the times, or skip this check with --no-time-check"},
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

TEST_F(AssembleCli, BadSimulateInputGivesOneLineAndNoOutput) {
  namespace fs = std::filesystem;
  const std::string scene = (dir / "scene.exr").string();
  test::writeBytes(dir / "corrupt.exr", "not an exr");
  test::writeBytes(dir / "afile", "x");
  // An output folder that already holds a folder named like the third frame: the first two
  // frames can be written, the third cannot.
  fs::create_directories(dir / "blocked" / "2.png" / "inside");
  struct Case {
    std::vector<std::string> args;
    std::string expected;  // in the one error line
    int exitCode = 1;      // 2: refused by the option parser
  };
  const std::vector<Case> cases = {
      {{(dir / "missing.exr").string()}, "missing.exr"},
      {{(dir / "corrupt.exr").string()}, "corrupt.exr"},
      {{scene, "--response", "gamma:-1"}, "gamma must be positive"},
      {{scene, "--response", "cubic"},
       "--response cubic: use dorf:N, gamma:G or a response FILE.csv"},
      {{scene, "--response", "dorf:3", "--crf", (dir / "nocrf").string()}, "nocrf"},
      {{scene, "--response", "nofile.csv"}, "nofile.csv"},
      {{scene, "--stops", "-2,x,2"}, "--stops: 'x' is not a number"},
      {{scene, "--stops", "1"}, "at least 2 stops"},
      {{scene, "--stops", "0,0"}, "same exposure"},
      {{scene, "--bits", "12"}, "--bits", 2},
      {{scene, "--noise", "-1"}, "--noise", 2},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"simulate"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    args.push_back("-o");
    args.push_back((dir / "simout").string());
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, c.exitCode) << c.expected << ": " << r.err;
    EXPECT_EQ(r.errLines().size(), 1u) << c.expected << ": " << r.err;
    EXPECT_TRUE(contains(r.err, c.expected)) << "expected '" << c.expected << "' in: " << r.err;
    EXPECT_FALSE(fs::exists(dir / "simout")) << c.expected << ": no output folder on failure";
    fs::remove_all(dir / "simout");
  }
  // The output is a file, not a folder.
  {
    const auto r = runProbe({"simulate", scene, "-o", (dir / "afile").string()});
    EXPECT_EQ(r.exitCode, 1) << r.err;
    EXPECT_EQ(r.errLines().size(), 1u) << r.err;
    EXPECT_TRUE(contains(r.err, "afile")) << r.err;
    EXPECT_EQ(test::readBytes(dir / "afile"), "x") << "the file in the way is untouched";
  }
  // A frame that cannot be written: no frame and no exposures.txt is left in the folder.
  {
    const auto r = runProbe({"simulate", scene, "-o", (dir / "blocked").string()});
    EXPECT_EQ(r.exitCode, 1) << r.err;
    EXPECT_EQ(r.errLines().size(), 1u) << r.err;
    EXPECT_TRUE(contains(r.err, "2.png")) << r.err;
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(dir / "blocked"))
      if (e.path().filename() != "2.png") left.push_back(e.path().filename().string());
    EXPECT_TRUE(left.empty()) << left.size() << " files left behind, the first "
                              << (left.empty() ? "" : left[0]) << "; stderr: " << r.err;
  }
}

TEST_F(AssembleCli, FramesOfDifferentBitDepthsAreRefused) {
  // bracket.h promises an Error for images of different bit depths (validateBracket): the middle
  // frame as a 16-bit TIFF holding the same codes scaled by 257 (so its content is the same
  // picture), between two 8-bit PNGs.
  const auto b = dir / "bracket";
  const CodeImage eight = readCodeImage(b / "1.png");
  ASSERT_EQ(eight.bitsPerSample, 8);
  CodeImage sixteen(eight.width, eight.height, eight.channels, 16);
  for (std::size_t i = 0; i < eight.codes.size(); ++i)
    sixteen.codes[i] = static_cast<uint16_t>(eight.codes[i] * 257);
  writeCodeImage(dir / "1.tif", sixteen);
  ASSERT_EQ(readCodeImage(dir / "1.tif").bitsPerSample, 16);
  const auto r = runProbe({"assemble", (b / "0.png").string(), (dir / "1.tif").string(),
                           (b / "2.png").string(), "--times", "1/400,1/100,1/25", "-o",
                           (dir / "mixed.exr").string()});
  EXPECT_EQ(r.exitCode, 1) << r.out << r.err;
  ASSERT_EQ(r.errLines().size(), 1u) << r.err;
  EXPECT_TRUE(contains(r.err, "1.tif")) << r.err;
  EXPECT_TRUE(contains(r.err, "16-bit")) << r.err;
  EXPECT_TRUE(contains(r.err, "8-bit")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "mixed.exr"));
  for (const std::string& name : dir.entries())
    EXPECT_EQ(name.find(".probe-tmp"), std::string::npos) << name;
}

TEST_F(AssembleCli, ATruncatedFrameIsNamedAndNothingIsWritten) {
  // The middle frame cut to half its bytes: its header is intact, its pixel data ends early.
  const auto b = dir / "bracket";
  const std::string whole = test::readBytes(b / "1.png");
  ASSERT_GT(whole.size(), 1000u);
  std::filesystem::create_directories(dir / "cut");
  for (const char* f : {"0.png", "2.png", "exposures.txt"})
    std::filesystem::copy_file(b / f, dir / "cut" / f);
  test::writeBytes(dir / "cut" / "1.png", whole.substr(0, whole.size() / 2));
  for (const bool viaList : {true, false}) {
    std::vector<std::string> args = {"assemble"};
    if (viaList) {
      args.insert(args.end(), {"--list", (dir / "cut" / "exposures.txt").string()});
    } else {
      args.insert(args.end(), {(dir / "cut" / "0.png").string(), (dir / "cut" / "1.png").string(),
                               (dir / "cut" / "2.png").string(), "--times", "1/400,1/100,1/25"});
    }
    args.insert(args.end(), {"-o", (dir / "cut.exr").string()});
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, 1) << r.out << r.err;
    ASSERT_EQ(r.errLines().size(), 1u) << r.err;
    EXPECT_TRUE(contains(r.err, (dir / "cut" / "1.png").string()))
        << "the line names the cut frame: " << r.err;
    EXPECT_FALSE(contains(r.err, "0.png") || contains(r.err, "2.png")) << "and only it: " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "cut.exr"));
  }
  for (const std::string& name : dir.entries())
    EXPECT_EQ(name.find(".probe-tmp"), std::string::npos) << name;
}

TEST(AssembleMemorial, TheReadmeCommandsWork) {
  test::TempDir dir;
  const std::string list = (test::sharedData() / "memorial/exposures.txt").string();
  const auto plain = runProbe({"assemble", "--list", list, "-o", (dir / "m.exr").string()});
  ASSERT_EQ(plain.exitCode, 0) << plain.err;
  const auto aligned =
      runProbe({"assemble", "--list", list, "-o", (dir / "ma.exr").string(), "--align"});
  ASSERT_EQ(aligned.exitCode, 0) << aligned.err;
  EXPECT_TRUE(contains(aligned.out, "  frame      memorial0061.png shift ")) << aligned.out;
  const Image m = readImage(dir / "m.exr");
  EXPECT_EQ(m.width, 512);
  EXPECT_EQ(m.height, 768);
  EXPECT_GT(luminanceStats(m).dynamicRangeStops, 12.0) << "Memorial spans well over 12 stops";

  // Against the authors' own radiance map. Both are defined only up to scale, so ours is scaled
  // by one factor (the median of the reference / ours luminance ratios: a fit that the few
  // badly merged pixels cannot pull), then compared per pixel:
  // |s L - L_ref| / L_ref, median over the pixels that no frame marks pure blue (the authors'
  // shifted borders) and where both maps are positive (as tests/bench/assemble_bench.cpp does,
  // there per channel).
  const Image reference = readImage(test::sharedData() / "memorial/memorial.hdr");
  ASSERT_EQ(reference.width, m.width);
  ASSERT_EQ(reference.height, m.height);
  std::vector<std::uint8_t> use(m.pixelCount(), 1);
  for (const auto& e : readExposureList(list)) {
    const CodeImage frame = readCodeImage(e.file);
    for (std::size_t p = 0; p < use.size(); ++p) {
      const uint16_t* c = frame.codes.data() + p * frame.channels;
      if (c[0] == 0 && c[1] == 0 && c[2] == 255) use[p] = 0;
    }
  }
  auto luminance = [](const Image& im, std::size_t p) {
    const float* c = im.pixels.data() + p * im.channels;
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
  };
  std::vector<double> ratios;
  std::vector<std::size_t> used;
  for (std::size_t p = 0; p < use.size(); ++p) {
    const double ours = luminance(m, p), theirs = luminance(reference, p);
    if (!use[p] || !(ours > 0) || !(theirs > 0) || !std::isfinite(ours)) continue;
    ratios.push_back(theirs / ours);
    used.push_back(p);
  }
  ASSERT_GT(used.size(), use.size() / 2) << "most of the picture is compared";
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double scale = median(ratios);
  std::vector<double> differences;
  for (std::size_t p : used) {
    const double theirs = luminance(reference, p);
    differences.push_back(std::abs(scale * luminance(m, p) - theirs) / theirs);
  }
  const double difference = median(differences);
  std::printf(
      "Memorial against memorial.hdr: %zu pixels, scale %.4g, median relative luminance difference "
      "%.2f %%\n",
      used.size(), scale, 100 * difference);
  // Measured on this build (Release, g++ 12): 3.93 %. Allowed: 5 %, i.e. that plus a margin of
  // about one point (a quarter of it) for legitimate changes to sampling, smoothing or the
  // merge weights; a wrong response (e.g. a linear one on this film) is far beyond it.
  EXPECT_LT(difference, 0.05)
      << "median relative luminance difference to memorial.hdr after one scale " << scale << ": "
      << difference;
}

TEST_F(AssembleCli, NoTimeCheckAssemblesAContradictingList) {
  const std::filesystem::path b = dir / "bracket";
  const auto r = runProbe({"assemble", (b / "0.png").string(), (b / "1.png").string(),
                           (b / "2.png").string(), "--times", "1/25,1/100,1/400", "--no-time-check",
                           "-o", (dir / "forced.exr").string()});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "forced.exr"));
  EXPECT_FALSE(contains(r.out, "  times ")) << "no check, no line: " << r.out;
  // The fit that such a list gives is one no camera could produce: a warning names the causes.
  EXPECT_TRUE(contains(r.err, "probe: warning: the response fit's residual is")) << r.err;
  EXPECT_TRUE(contains(r.err, "likely wrong exposure times")) << r.err;
}

TEST_F(AssembleCli, ReportsTheFitResidualInCodeLevelsWithoutAWarningOnConsistentBrackets) {
  for (const std::filesystem::path& list :
       {dir / "bracket/exposures.txt", test::sharedData() / "memorial/exposures.txt",
        test::sharedData() / "brackets/sculpture_garden/exposures.txt"}) {
    const auto r =
        runProbe({"assemble", "--list", list.string(), "-o", (dir / "fit.exr").string()});
    ASSERT_EQ(r.exitCode, 0) << list << r.err;
    EXPECT_TRUE(contains(r.out, "  fit        residual per sample ")) << r.out;
    EXPECT_TRUE(contains(r.out, " code levels RMS (noise of a sample ")) << r.out;
    EXPECT_FALSE(contains(r.err, "warning")) << list << ": " << r.err << r.out;
  }
}

TEST_F(AssembleCli, RefineTimesReportsAndUsesTheRatiosFromTheImages) {
  // A linear camera with its listed times off by up to 10 %, as `probe simulate --time-error`
  // writes it, with the true times beside.
  const auto sim =
      runProbe({"simulate", (dir / "scene.exr").string(), "--response", "gamma:1", "--stops",
                "-2,-1,0,1,2", "--time-error", "0.1", "--seed", "2", "-o", (dir / "off").string()});
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  const Bracket listed = loadBracketFromList(dir / "off/exposures.txt");
  const Bracket truth = loadBracketFromList(dir / "off/true_exposures.txt");
  ASSERT_EQ(listed.size(), 5u);
  ASSERT_NE(listed.exposures, truth.exposures) << "the listed times must be off";
  const auto r = runProbe({"assemble", "--list", (dir / "off/exposures.txt").string(), "--response",
                           "linear", "--refine-times", "-o", (dir / "refined.exr").string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  // "  refined    0.png 1/400 s -> 0.00251 s (+0.4 %), ..." : every refined time within 1 % of
  // the truth, as a ratio to the reference (the middle frame keeps its listed time).
  const std::size_t line = r.out.find("  refined    ");
  ASSERT_NE(line, std::string::npos) << r.out;
  const std::string text = r.out.substr(line, r.out.find('\n', line) - line);
  std::vector<double> refined;
  for (std::size_t at = text.find("-> "); at != std::string::npos; at = text.find("-> ", at + 3))
    refined.push_back(std::strtod(text.c_str() + at + 3, nullptr));
  ASSERT_EQ(refined.size(), 5u) << text;
  for (std::size_t j = 0; j < 5; ++j) {
    const double error = (refined[j] / refined[2]) / (truth.exposures[j] / truth.exposures[2]) - 1;
    EXPECT_LT(std::abs(error), 0.01) << "frame " << j << ": " << text;
  }
  EXPECT_NEAR(refined[2], listed.exposures[2], 1e-5 * listed.exposures[2]);  // printed to 6 digits

  const auto robertson =
      runProbe({"assemble", "--list", (dir / "off/exposures.txt").string(), "--response",
                "robertson", "--refine-times", "-o", (dir / "r.exr").string()});
  EXPECT_EQ(robertson.exitCode, 1);
  EXPECT_TRUE(contains(robertson.err, "Robertson")) << robertson.err;
  EXPECT_EQ(std::count(robertson.err.begin(), robertson.err.end(), '\n'), 1) << robertson.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "r.exr"));
}

// ---------------------------------------------------------------------------------------------
// Deghosting (on by default), --reference, --save-masks, and `simulate --motion`

TEST_F(AssembleCli, DeghostingIsOnByDefaultAndReportsItsReferenceAndMotion) {
  const std::string list = (dir / "bracket/exposures.txt").string();
  const auto on = runProbe({"assemble", "--list", list, "-o", (dir / "on.exr").string()});
  ASSERT_EQ(on.exitCode, 0) << on.err;
  EXPECT_TRUE(contains(on.out, "  deghost    reference ")) << on.out;
  EXPECT_TRUE(contains(on.out, "(most well-exposed pixels)")) << on.out;
  EXPECT_TRUE(
      contains(on.out, "  motion     share of each frame's measurements left out as moving: "))
      << on.out;
  // A static scene: nothing moved, and the result is the plain merge's.
  EXPECT_TRUE(contains(on.out, "0.00 %")) << on.out;
  const auto off =
      runProbe({"assemble", "--list", list, "-o", (dir / "off.exr").string(), "--no-deghost"});
  ASSERT_EQ(off.exitCode, 0) << off.err;
  EXPECT_FALSE(contains(off.out, "deghost")) << off.out;
  const Image a = readImage(dir / "on.exr"), b = readImage(dir / "off.exr");
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i)
    differ += std::abs(a.pixels[i] / b.pixels[i] - 1.0f) > 1e-3f;
  EXPECT_LT(differ, a.pixels.size() / 1000)
      << differ << " of " << a.pixels.size() << " samples differ";
  const auto given = runProbe({"assemble", "--list", list, "-o", (dir / "given.exr").string(),
                               "--deghost", "--reference", (dir / "bracket/0.png").string()});
  ASSERT_EQ(given.exitCode, 0) << given.err;
  EXPECT_TRUE(contains(given.out, "reference 0.png (given)")) << given.out;
}

TEST_F(AssembleCli, BadDeghostingOptionsGiveOneLineAndNoOutput) {
  const std::string list = (dir / "bracket/exposures.txt").string();
  writeImage(dir / "other.png", test::renderLatLong(test::LobeEnvironment(3), 16));
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--reference", (dir / "other.png").string()},
       "is not one of the bracket's images (0.png, 1.png, 2.png)"},
      {{"--reference", "nowhere.png"},
       "--reference nowhere.png is not one of the bracket's images"},
      {{"--no-deghost", "--reference", "1.png"},
       "--reference needs deghosting, which --no-deghost turned off"},
      {{"--no-deghost", "--save-masks", (dir / "m").string()}, "--save-masks needs deghosting"},
  };
  for (const auto& [extra, expected] : cases) {
    std::vector<std::string> args = {"assemble", "--list", list, "-o", (dir / "fail.exr").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, 1) << expected << ": " << r.err;
    ASSERT_EQ(r.errLines().size(), 1u) << r.err;
    EXPECT_TRUE(contains(r.err, expected)) << "expected '" << expected << "' in: " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "fail.exr")) << "no output on failure";
    EXPECT_FALSE(std::filesystem::exists(dir / "m"));
  }
  // A name in the list that is not a file here still finds its frame.
  const auto byName = runProbe(
      {"assemble", "--list", list, "-o", (dir / "ok.exr").string(), "--reference", "1.png", "-q"});
  EXPECT_EQ(byName.exitCode, 0) << byName.err;
}

TEST_F(AssembleCli, SimulatedMotionWritesItsTruthAndTheMasksFindIt) {
  const auto sim =
      runProbe({"simulate", (dir / "scene.exr").string(), "--response", "dorf:20", "--crf",
                (test::sharedData() / "crf").string(), "--stops", "-2,-1,0,1,2", "--motion",
                "--seed", "4", "-o", (dir / "moving").string()});
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  EXPECT_TRUE(contains(sim.out, "truth.exr is the scene of 2.png")) << sim.out;
  const Image truth = readImage(dir / "moving/truth.exr");
  EXPECT_EQ(truth.width, 128);
  const auto again =
      runProbe({"simulate", (dir / "scene.exr").string(), "--response", "dorf:20", "--crf",
                (test::sharedData() / "crf").string(), "--stops", "-2,-1,0,1,2", "--motion",
                "--seed", "4", "-o", (dir / "again").string()});
  ASSERT_EQ(again.exitCode, 0) << again.err;
  for (const char* f : {"0.png", "4.png"})
    EXPECT_EQ(test::readBytes(dir / "moving" / f), test::readBytes(dir / "again" / f)) << f;
  const auto stray = runProbe(
      {"simulate", (dir / "scene.exr").string(), "--people", "3", "-o", (dir / "stray").string()});
  EXPECT_NE(stray.exitCode, 0);
  EXPECT_TRUE(contains(stray.err, "--people requires --motion")) << stray.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "stray"));
  // Pixels, not bytes: the EXR header carries the time it was written (capDate).
  EXPECT_EQ(readImage(dir / "again/truth.exr").pixels, truth.pixels);

  const auto r = runProbe({"assemble", "--list", (dir / "moving/exposures.txt").string(), "-o",
                           (dir / "m.exr").string(), "--reference", "2.png", "--save-masks",
                           (dir / "masks").string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  for (int j = 0; j < 5; ++j) {
    const CodeImage mask = readCodeImage(dir / "masks" / (std::to_string(j) + ".motion.png"));
    ASSERT_EQ(mask.channels, 1);
    ASSERT_EQ(mask.bitsPerSample, 8);
    ASSERT_EQ(mask.width, 128);
    std::size_t moving = 0;
    for (std::uint16_t v : mask.codes) moving += v == 255;
    if (j == 2) {
      EXPECT_EQ(moving, 0u) << "the reference is never left out";
    } else {
      EXPECT_GT(moving, mask.codes.size() / 100)
          << j << ".motion.png: people and a car crossed the frame";
    }
  }
  for (const std::string& name : dir.entries())
    EXPECT_EQ(name.find(".probe-tmp"), std::string::npos) << name;
}

TEST(AssembleAlign, AShakenBracketIsRegisteredToItsTrueMotion) {
  // probe simulate --shake writes the true transforms (shake.txt); the reported shift at each
  // frame's centre matches them within the 0.3 px.
  test::TempDir dir;
  const auto sim =
      runProbe({"simulate", (test::sharedData() / "probes/latlong/lobby.exr").string(), "--stops",
                "-2,0,2", "--shake", "0.015,1,0.003", "--seed", "3", "-o", (dir / "b").string()});
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  std::ifstream truth(dir / "b/shake.txt");
  std::string line;
  std::vector<std::string> names;
  std::vector<Homography> transforms;
  while (std::getline(truth, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string name;
    Homography h;
    in >> name;
    for (double& v : h.m) in >> v;
    ASSERT_TRUE(in) << line;
    names.push_back(name);
    transforms.push_back(h);
  }
  ASSERT_EQ(names.size(), 3u);
  const auto r = runProbe({"assemble", "--list", (dir / "b/exposures.txt").string(), "--align",
                           "-o", (dir / "a.exr").string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto shifts = reportedShifts(r.out, names);
  ASSERT_EQ(shifts.size(), 3u) << r.out;
  const double cx = (512 - 1) / 2.0, cy = (256 - 1) / 2.0;
  for (std::size_t j = 0; j < 3; ++j) {
    const Homography g = transforms[j].inverse();
    const auto c = g.apply(cx, cy), px = g.apply(cx + 1, cy);
    EXPECT_NEAR(shifts[j][0], c[0] - cx, 0.3) << names[j] << "; " << r.out;
    EXPECT_NEAR(shifts[j][1], c[1] - cy, 0.3) << names[j] << "; " << r.out;
    // The rotation at the centre: 0.05 degree is 0.2 px at the frame's side.
    const double degrees = std::atan2(px[1] - c[1], px[0] - c[0]) * 57.29577951308232;
    const std::size_t at = r.out.find("  frame      " + names[j] + " shift ");
    double reported = 1e9;
    ASSERT_NE(at, std::string::npos) << r.out;
    ASSERT_EQ(std::sscanf(r.out.c_str() + r.out.find("rotation ", at) + 9, "%lf", &reported), 1)
        << r.out;
    EXPECT_NEAR(reported, degrees, 0.05) << names[j] << "; " << r.out;
  }
  EXPECT_TRUE(contains(r.out, "each pixel merged from the frames that cover it")) << r.out;
  // The merge is not blurred: the response fits the aligned shaken frames about as well as the
  // same camera's tripod bracket (2.5x the noise; 2.7x here), where unaligned they are 15.8x off
  // (without deghosting, which would take the misregistration for motion and solve again
  // without it: 5.7x).
  const auto tripod =
      runProbe({"simulate", (test::sharedData() / "probes/latlong/lobby.exr").string(), "--stops",
                "-2,0,2", "--seed", "3", "-o", (dir / "t").string()});
  ASSERT_EQ(tripod.exitCode, 0) << tripod.err;
  const auto still = runProbe({"assemble", "--list", (dir / "t/exposures.txt").string(), "--align",
                               "-o", (dir / "t.exr").string()});
  const auto unaligned = runProbe({"assemble", "--list", (dir / "b/exposures.txt").string(),
                                   "--no-deghost", "-o", (dir / "u.exr").string()});
  ASSERT_EQ(still.exitCode, 0) << still.err;
  const double aligned = fitResidualOverNoise(r.out), reference = fitResidualOverNoise(still.out),
               moved = fitResidualOverNoise(unaligned.out);
  EXPECT_GT(reference, 0) << still.out;
  EXPECT_LT(aligned, 1.5 * reference) << "aligned " << aligned << ", tripod " << reference;
  EXPECT_GT(moved, 3 * aligned) << "unaligned " << moved << ", aligned " << aligned;
  const auto crop = runProbe({"assemble", "--list", (dir / "b/exposures.txt").string(),
                              "--align-crop", "-o", (dir / "c.exr").string()});
  ASSERT_EQ(crop.exitCode, 0) << crop.err;
  EXPECT_TRUE(contains(crop.out, "the area every frame covers")) << crop.out;
  EXPECT_LT(readImage(dir / "c.exr").width, 512);
}

TEST(AssembleAlign, FramesShakenOutOfTheFrameAreOneErrorAndNoOutput) {
  // A tripod bracket of the lobby probe whose first and last frames are replaced by the other
  // half of the panorama, upside down: they share nothing with the middle one (a camera pointed
  // elsewhere). (Crops of different parts of Memorial are not used: their film grain leaves too
  // little structure outside the noise band, and they are kept as unmeasured instead.)
  test::TempDir dir;
  const auto sim = runProbe({"simulate", (test::sharedData() / "probes/latlong/lobby.exr").string(),
                             "--stops", "-2,0,2", "-o", (dir / "b").string()});
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  std::string list;
  const std::vector<std::string> seconds = {"1/400", "1/100", "1/25"};
  for (std::size_t j = 0; j < 3; ++j) {
    const CodeImage frame = readCodeImage(dir / "b" / (std::to_string(j) + ".png"));
    CodeImage away = frame;
    if (j != 1)
      for (int y = 0; y < frame.height; ++y)
        for (int x = 0; x < frame.width; ++x)
          std::copy_n(frame.pixel((x + frame.width / 2) % frame.width, frame.height - 1 - y),
                      frame.channels, away.pixel(x, y));
    writeCodeImage(dir / ("s" + std::to_string(j) + ".png"), away);
    list += "s" + std::to_string(j) + ".png " + seconds[j] + "\n";
  }
  test::writeBytes(dir / "list.txt", list);
  const auto r = runProbe({"assemble", "--list", (dir / "list.txt").string(), "--align",
                           "--no-time-check", "-o", (dir / "a.exr").string()});
  EXPECT_EQ(r.exitCode, 1) << r.out;
  ASSERT_EQ(r.errLines().size(), 1u) << r.err;
  EXPECT_TRUE(contains(r.err, "cannot be registered to s1.png")) << r.err;
  EXPECT_TRUE(contains(r.err, "s2.png") || contains(r.err, "s0.png")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "a.exr"));
}

}  // namespace
}  // namespace probe
