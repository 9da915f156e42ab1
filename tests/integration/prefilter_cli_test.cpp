// `probe prefilter` end to end: a KTX2 chain whose levels hold what prefilterGgx makes (read
// back against the library on the same cube), the roughness of every level in its key/value data
// and in `probe info`, and one clear line and no output for bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "probe/core/image_io.h"
#include "probe/layout/convert.h"
#include "probe/layout/ktx2.h"
#include "probe/layout/probe_file.h"
#include "probe/lighting/dfg.h"
#include "probe/lighting/prefilter.h"
#include "probe/lighting/sh.h"
#include "support/paths.h"
#include "support/run.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

namespace fs = std::filesystem;
using test::runProbe;

const std::string kSunset = std::string(PROBE_SOURCE_DIR) + "/samples/probes/sunset.exr";

void expectOneErrorLine(const test::RunResult& r, const std::string& mustContain) {
  EXPECT_NE(r.exitCode, 0);
  const auto lines = r.errLines();
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_NE(lines[0].find(mustContain), std::string::npos) << lines[0];
}

TEST(PrefilterCli, WritesTheChainWithItsRoughness) {
  test::TempDir dir;
  const std::string out = (dir / "specular.ktx2").string();
  const auto r = runProbe({"prefilter", kSunset, "-o", out, "--float"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  // The 512 x 256 sunset fills 128-texel faces: 8 levels, roughness i / 7.
  EXPECT_NE(r.out.find("8 levels, 128 px faces at level 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("level 7       1 px  roughness 1"), std::string::npos) << r.out;
  const Ktx2Header h = readKtx2Header(out);
  EXPECT_EQ(h.faceSize, 128);
  EXPECT_EQ(h.levels, 8);
  std::string roughness;
  for (const auto& [key, value] : h.keyValues)
    if (key == "probe.roughness") roughness = value;
  EXPECT_EQ(roughness, "0,0.142857,0.285714,0.428571,0.571429,0.714286,0.857143,1");
  // Level 0 is the probe's cube map; the library on the same cube gives the same levels (the
  // file's level 0 is read back here; the reader reads only level 0).
  const LoadedProbe probe = loadProbe(kSunset);
  const Cubemap cube = convertToCubemap(probe.environment(), 128);
  const Cubemap first = readKtx2(out);
  double worst = 0;
  for (int f = 0; f < 6; ++f)
    for (std::size_t p = 0; p < first.faces[f].pixelCount(); ++p)
      for (int c = 0; c < 3; ++c) {
        const double want = cube.faces[f].pixels[p * cube.channels + c];
        worst = std::max(worst,
                         std::abs(first.faces[f].pixels[p * 4 + c] - want) / std::max(want, 1e-6));
      }
  EXPECT_LT(worst, 1e-6) << "level 0 is the probe itself";
  const auto info = runProbe({"info", out});
  ASSERT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(info.out.find("GGX prefiltered (probe prefilter): roughness per level 0,0.142857"),
            std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("spherical harmonics of the radiance and irradiance in key probe.sh"),
            std::string::npos)
      << info.out;
}

TEST(PrefilterCli, LevelsAndSizeAsAsked) {
  test::TempDir dir;
  const std::string out = (dir / "s.ktx2").string();
  const auto r = runProbe({"prefilter", kSunset, "-o", out, "--size", "32", "--levels", "3"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const Ktx2Header h = readKtx2Header(out);
  EXPECT_EQ(h.faceSize, 32);
  EXPECT_EQ(h.levels, 3);
  EXPECT_NE(r.out.find("level 2       8 px  roughness 1"), std::string::npos) << r.out;
}

TEST(PrefilterCli, ShPrintsTheCoefficientsTheLibraryComputes) {
  const auto r = runProbe({"sh", kSunset, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["bands"], 3);
  ASSERT_EQ(j["radiance"].size(), 9u);
  ASSERT_EQ(j["irradiance"].size(), 9u);
  const LoadedProbe probe = loadProbe(kSunset);  // a lat-long: integrated over its own pixels
  const SphericalHarmonics want = projectShLatLong(std::get<LayoutImageProbe>(probe.source).image);
  const double a[9] = {std::numbers::pi,         2 * std::numbers::pi / 3, 2 * std::numbers::pi / 3,
                       2 * std::numbers::pi / 3, std::numbers::pi / 4,     std::numbers::pi / 4,
                       std::numbers::pi / 4,     std::numbers::pi / 4,     std::numbers::pi / 4};
  for (int i = 0; i < 9; ++i)
    for (int k = 0; k < 3; ++k) {
      const double l = j["radiance"][i][k], e = j["irradiance"][i][k];
      EXPECT_NEAR(l, want.coefficients[i][k], 1e-6 * std::abs(want.coefficients[0][k]))
          << i << "," << k;
      EXPECT_NEAR(e, a[i] * l, 1e-6 * std::abs(e) + 1e-9) << i << "," << k;
    }
  const auto text = runProbe({"sh", kSunset, "--bands", "2"});
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("(1, 1)  0.488603 x"), std::string::npos) << text.out;
  EXPECT_EQ(text.out.find("(2,-2)"), std::string::npos) << text.out;
  expectOneErrorLine(runProbe({"sh", kSunset, "--bands", "4"}), "--bands 4");
  expectOneErrorLine(runProbe({"sh", kSunset, "--window", "gauss"}), "--window gauss");
  const auto windowed = runProbe({"sh", kSunset, "--window", "hann"});
  EXPECT_NE(windowed.out.find("band 1 x 0.75, band 2 x 0.25"), std::string::npos) << windowed.out;
}

TEST(PrefilterCli, IrradianceWritesTheDiffuseCube) {
  test::TempDir dir;
  const std::string out = (dir / "irradiance.ktx2").string();
  const auto r = runProbe({"prefilter", kSunset, "--irradiance", "-o", out, "--float"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const Ktx2Header h = readKtx2Header(out);
  EXPECT_EQ(h.faceSize, 32);
  EXPECT_EQ(h.levels, 1);
  bool hasSh = false;
  for (const auto& [key, value] : h.keyValues)
    hasSh |= key == "probe.sh" && value.find("\"irradiance\"") != std::string::npos;
  EXPECT_TRUE(hasSh);
  const auto info = runProbe({"info", out});
  EXPECT_NE(info.out.find(
                "diffuse irradiance E(n) / pi (probe prefilter --irradiance); spherical harmonics"),
            std::string::npos)
      << info.out;
  const Cubemap got = readKtx2(out);
  const Cubemap want = irradianceCube(convertToCubemap(loadProbe(kSunset).environment(), 64), 32);
  double worst = 0;
  for (int f = 0; f < 6; ++f)
    for (std::size_t p = 0; p < got.faces[f].pixelCount(); ++p)
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(static_cast<double>(got.faces[f].pixels[p * 4 + c]) -
                                         want.faces[f].pixels[p * 4 + c]) /
                                    want.faces[f].pixels[p * 4 + c]);
  EXPECT_LT(worst, 1e-6);
}

TEST(PrefilterCli, DfgWritesTheTableAsLaidOut) {
  test::TempDir dir;
  const std::string out = (dir / "dfg.exr").string();
  const auto r = runProbe({"dfg", "-o", out, "--size", "16", "--samples", "256"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("single scattering"), std::string::npos) << r.out;
  const Image t = readImage(out);
  ASSERT_EQ(t.width, 16);
  const auto want =
      dfgAt((3 + 0.5) / 16, (12 + 0.5) / 16, 256);  // column 3: n.v; row 12: roughness
  EXPECT_FLOAT_EQ(t.pixel(3, 12)[0], static_cast<float>(want[0]));
  EXPECT_FLOAT_EQ(t.pixel(3, 12)[1], static_cast<float>(want[1]));
  expectOneErrorLine(runProbe({"dfg", "-o", (dir / "dfg.png").string()}), "dfg.png");
  EXPECT_FALSE(fs::exists(dir / "dfg.png"));
  // The same table as an RG16F KTX2, described by probe info.
  const std::string ktx = (dir / "dfg.ktx2").string();
  ASSERT_EQ(runProbe({"dfg", "-o", ktx, "--size", "16", "--samples", "256"}).exitCode, 0);
  Ktx2Header h;
  const Image k = readKtx2Table(ktx, {}, &h);
  ASSERT_EQ(k.width, 16);
  EXPECT_NEAR(k.at(3, 12, 0), want[0], 1e-3 * want[0]);  // half precision
  EXPECT_NEAR(k.at(3, 12, 1), want[1], 1e-3 * want[1] + 1e-6);
  const auto info = runProbe({"info", ktx});
  EXPECT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(info.out.find("ktx2 table"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("split-sum DFG table"), std::string::npos) << info.out;
}

TEST(PrefilterCli, BadInputGetsOneLineAndNoOutput) {
  test::TempDir dir;
  const std::string out = (dir / "out.ktx2").string();
  expectOneErrorLine(runProbe({"prefilter", kSunset, "-o", (dir / "out.exr").string()}), "out.exr");
  expectOneErrorLine(runProbe({"prefilter", kSunset, "-o", out, "--size", "24"}), "--size 24");
  expectOneErrorLine(runProbe({"prefilter", kSunset, "-o", out, "--size", "8", "--levels", "5"}),
                     "--levels 5");
  expectOneErrorLine(runProbe({"prefilter", kSunset, "-o", out, "--tolerance", "0"}),
                     "--tolerance");
  expectOneErrorLine(runProbe({"prefilter", (dir / "missing.exr").string(), "-o", out}),
                     "missing.exr");
  std::ofstream(dir / "corrupt.exr") << "not an image";
  expectOneErrorLine(runProbe({"prefilter", (dir / "corrupt.exr").string(), "-o", out}),
                     "corrupt.exr");
  expectOneErrorLine(runProbe({"prefilter", kSunset, "-o", out, "--ball-distance", "3"}),
                     "are for mirror balls");
  EXPECT_FALSE(fs::exists(out));
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().extension(), ".exr") << "left behind: " << entry.path();
}

}  // namespace
}  // namespace probe
