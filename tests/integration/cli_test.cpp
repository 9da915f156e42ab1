// `probe` end to end: help and version, `probe info` on the real data (text and JSON), and one
// clear error line with a non-zero exit for every kind of bad file.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "probe/core/image_io.h"
#include "probe/version.h"
#include "support/paths.h"
#include "support/run.h"
#include "support/synthetic.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

namespace fs = std::filesystem;
using test::runProbe;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(Cli, VersionAndHelp) {
  const auto version = runProbe({"--version"});
  EXPECT_EQ(version.exitCode, 0);
  EXPECT_TRUE(contains(version.out, "probe " PROBE_VERSION_STRING)) << version.out;

  const auto help = runProbe({"--help"});
  EXPECT_EQ(help.exitCode, 0);
  EXPECT_TRUE(contains(help.out, "info")) << help.out;

  const auto infoHelp = runProbe({"info", "--help"});
  EXPECT_EQ(infoHelp.exitCode, 0);
  EXPECT_TRUE(contains(infoHelp.out, "--json")) << infoHelp.out;
  EXPECT_TRUE(contains(infoHelp.out, "--max-pixels")) << infoHelp.out;
}

TEST(Cli, UsageErrorsExitTwoWithOneLine) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{}, {"frobnicate"}, {"info"}, {"info", "--bogus", "x.exr"}}) {
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.errLines().size(), 1u) << r.err;
  }
}

TEST(Cli, InfoOnTheRealProbesAndPhotos) {
  const fs::path data = test::sharedData();
  struct Case {
    fs::path file;
    std::string size, layout;
  };
  std::vector<Case> cases;
  for (const char* name : {"grace_cross", "rnl_cross", "stpeters_cross"})
    cases.push_back({data / "probes/cross" / (std::string(name) + ".hdr"), "768 x 1024", "vcross"});
  for (const char* name : {"city", "forest", "lobby", "night", "studio", "sunset"})
    cases.push_back(
        {data / "probes/latlong" / (std::string(name) + ".exr"), "512 x 256", "latlong"});
  for (const auto& e : fs::directory_iterator(data / "memorial"))
    if (e.path().extension() == ".png") cases.push_back({e.path(), "512 x 768", "unknown"});

  // One run over every file (each run of the tool costs ~0.4 s of dynamic loading here); the
  // report is one block per file, separated by blank lines, in argument order.
  std::vector<std::string> args = {"info"};
  for (const Case& c : cases) args.push_back(c.file.string());
  const auto r = runProbe(args);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  std::vector<std::string> blocks;
  for (std::size_t start = 0; start < r.out.size();) {
    std::size_t end = r.out.find("\n\n", start);
    if (end == std::string::npos) end = r.out.size();
    blocks.push_back(r.out.substr(start, end - start));
    start = end + 2;
  }
  ASSERT_EQ(blocks.size(), cases.size()) << r.out;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    EXPECT_EQ(blocks[i].rfind(c.file.string() + "\n", 0), 0u) << blocks[i];
    EXPECT_TRUE(contains(blocks[i], c.size)) << c.file << "\n" << blocks[i];
    EXPECT_TRUE(contains(blocks[i], "  layout     " + c.layout + " (")) << c.file << "\n"
                                                                        << blocks[i];
  }

  const auto angular = runProbe({"info", (data / "probes/angular/rnl_probe.hdr").string()});
  EXPECT_EQ(angular.exitCode, 0);
  EXPECT_TRUE(contains(angular.out, "900 x 900")) << angular.out;
  EXPECT_TRUE(contains(angular.out, "layout     angular") ||
              contains(angular.out, "layout     ambiguous (angular or mirrorball)"))
      << angular.out;

  const auto memorialHdr = runProbe({"info", (data / "memorial/memorial.hdr").string()});
  EXPECT_TRUE(contains(memorialHdr.out, "range ")) << "HDR files report their range";
  EXPECT_TRUE(contains(memorialHdr.out, " stops")) << memorialHdr.out;
}

TEST(Cli, InfoJsonIsOneObjectPerFile) {
  const fs::path data = test::sharedData();
  std::vector<std::string> args = {"info", "--json"};
  for (const auto& e : fs::directory_iterator(data / "probes/latlong"))
    args.push_back(e.path().string());
  args.push_back((data / "probes/cross/grace_cross.hdr").string());
  args.push_back((data / "brackets/sculpture_garden/1.tif").string());
  const auto r = runProbe(args);
  ASSERT_EQ(r.exitCode, 0) << r.err;

  std::vector<nlohmann::json> objects;
  std::size_t start = 0;
  for (std::size_t end; (end = r.out.find('\n', start)) != std::string::npos; start = end + 1)
    objects.push_back(nlohmann::json::parse(r.out.substr(start, end - start)));
  ASSERT_EQ(objects.size(), args.size() - 2) << r.out;

  std::uint64_t negatives = 0;
  for (const auto& j : objects) {
    const std::string file = j.at("file");
    if (contains(file, "latlong")) {
      EXPECT_EQ(j.at("layout"), "latlong") << file;
      EXPECT_EQ(j.at("width"), 512);
      EXPECT_EQ(j.at("pixel_type"), "half");
      EXPECT_EQ(j.at("invalid_pixels").at("nan"), 0);
      negatives += j.at("invalid_pixels").at("negative").get<std::uint64_t>();
      EXPECT_GT(j.at("luminance").at("dynamic_range_stops").get<double>(), 5.0) << file;
      EXPECT_TRUE(j.at("exposure").at("time_s").is_null()) << "unknown is null, never 0";
    } else if (contains(file, "grace_cross")) {
      EXPECT_EQ(j.at("layout"), "vcross");
      EXPECT_EQ(j.at("height"), 1024);
    } else {
      EXPECT_EQ(j.at("pixel_type"), "uint8");
      EXPECT_EQ(j.at("exposure").at("f_number"), 8.0);
      EXPECT_EQ(j.at("codes").at("bits"), 8);
      EXPECT_EQ(j.at("layout"), "unknown");
    }
  }
  EXPECT_GT(negatives, 0u);
}

// A file of every bad kind, made in a temporary folder.
class BadFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directory(dir / "folder.exr");
    test::writeBytes(dir / "empty.exr", "");
    test::writeBytes(dir / "text.exr", std::string(2000, 'x'));
    test::writeBytes(
        dir / "huge.hdr",
        "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1000000 +X 1000000\n" + std::string(64, '\x01'));
    const Image noise = test::randomImage(200, 100, 3, 1, 0.0f, 8.0f);
    for (const char* name : {"cut.hdr", "cut.exr", "cut.png"}) {
      writeImage(dir / name, noise);
      const std::string bytes = test::readBytes(dir / name);
      test::writeBytes(dir / name, bytes.substr(0, bytes.size() / 2));
    }
  }
  test::TempDir dir;
};

TEST_F(BadFiles, EachGivesOneLineNamingTheFileAndExitOne) {
  for (const char* name : {"missing.exr", "folder.exr", "empty.exr", "text.exr", "huge.hdr",
                           "cut.hdr", "cut.exr", "cut.png"}) {
    const std::string path = (dir / name).string();
    const auto r = runProbe({"info", path});
    EXPECT_EQ(r.exitCode, 1) << name << ": " << r.err;
    ASSERT_EQ(r.errLines().size(), 1u) << name << ":\n" << r.err;
    EXPECT_TRUE(contains(r.errLines()[0], path)) << r.err;
    EXPECT_TRUE(r.out.empty()) << name << " printed:\n" << r.out;
    std::printf("  %s\n", r.errLines()[0].c_str());
  }
}

TEST_F(BadFiles, GoodFilesStillReportedBesideBadOnes) {
  const std::string good = (test::sharedData() / "probes/latlong/city.exr").string();
  const auto r = runProbe({"info", good, (dir / "text.exr").string(), good});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_EQ(r.errLines().size(), 1u) << r.err;
  std::size_t reports = 0;
  for (std::size_t at = r.out.find("  layout     latlong"); at != std::string::npos;
       at = r.out.find("  layout     latlong", at + 1))
    ++reports;
  EXPECT_EQ(reports, 2u) << r.out;
}

TEST_F(BadFiles, MaxPixelsOptionRefusesLargeFiles) {
  const std::string city = (test::sharedData() / "probes/latlong/city.exr").string();
  const auto r = runProbe({"info", "--max-pixels", "1000", city});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_TRUE(contains(r.err, "more than the limit of 1000")) << r.err;
}

}  // namespace
}  // namespace probe
