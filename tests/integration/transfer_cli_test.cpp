// `probe convert --input-transfer`: 8- and 16-bit inputs decoded to linear light in float outputs,
// LDR outputs that keep their codes, and one clear line for every bad transfer.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "probe/assemble/response.h"
#include "probe/core/image_io.h"
#include "support/run.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

// An 8-bit response of `channels` channels, g(z) = k ln((z + 1) / 100): linear = ((z + 1) / 100)^k
// up to the top code's normalisation.
ResponseCurve powerResponse(int channels, double k) {
  ResponseCurve response;
  response.bits = 8;
  response.logExposure.assign(channels, std::vector<double>(256));
  for (int c = 0; c < channels; ++c)
    for (int z = 0; z < 256; ++z) response.logExposure[c][z] = k * std::log((z + 1.0) / 100.0);
  return response;
}

namespace fs = std::filesystem;
using test::runProbe;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// IEC 61966-2-1's decode: the independent reference.
double srgbToLinear(double v) {
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

// Half output (relative step 2^-11 = 4.9e-4, rounding half of it) plus OpenColorIO's continuous
// sRGB against the standard's rounded constants (2.4e-4 relative at most): 1e-3 relative.
constexpr double kHalfRelTol = 1e-3;
constexpr int kW = 64, kH = 32;  // a lat-long whose default output size is its own

// Every 8-bit code appears in every channel (64 x 32 = 2048 pixels, 8 times each code).
CodeImage allCodes(int bits = 8) {
  CodeImage codes(kW, kH, 3, bits);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const int i = y * kW + x;
      uint16_t* p = codes.pixel(x, y);
      const int scale = bits == 8 ? 1 : 257;
      p[0] = static_cast<uint16_t>((i % 256) * scale);
      p[1] = static_cast<uint16_t>((255 - i % 256) * scale);
      p[2] = static_cast<uint16_t>(((i * 7 + 3) % 256) * scale);
    }
  return codes;
}

// The output's colour samples against want(code of the input sample), relative.
void expectDecoded(const fs::path& exr, const CodeImage& codes, double (*want)(double),
                   const std::string& what, double relTol = kHalfRelTol) {
  const Image out = readImage(exr);
  ASSERT_EQ(out.width, codes.width);
  ASSERT_EQ(out.height, codes.height);
  double worst = 0;
  std::size_t worstAt = 0;
  for (std::size_t p = 0; p < codes.pixelCount(); ++p)
    for (int c = 0; c < 3; ++c) {
      const double w =
          want(codes.code(p * codes.channels + c) / static_cast<double>(codes.maxCode()));
      const double got = out.pixels[p * out.channels + c];
      const double err = std::abs(got - w) / std::max(w, 1e-4);
      if (err > worst) worst = err, worstAt = p * codes.channels + c;
    }
  EXPECT_LE(worst, relTol) << what << ": worst relative error " << worst << " at code "
                           << codes.code(worstAt);
}

struct Dirs {
  test::TempDir in, out;
  std::string input(const std::string& name) const { return (in / name).string(); }
  std::string output(const std::string& name) const { return (out / name).string(); }
};

TEST(TransferCli, JpegToExrWritesLinearValues) {
  Dirs d;
  writeCodeImage(d.in / "photo.jpg", allCodes());
  const CodeImage codes = readCodeImage(d.in / "photo.jpg");  // what the JPEG decodes to
  const auto r =
      runProbe({"convert", d.input("photo.jpg"), "--to", "latlong", "-o", d.output("env.exr")});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(contains(r.out,
                       "  input      8-bit codes decoded as sRGB (the default for integer files; "
                       "--input-transfer overrides)"))
      << r.out;
  expectDecoded(d.out / "env.exr", codes, srgbToLinear, "photo.jpg, sRGB");
}

TEST(TransferCli, LinearGammaAndResponseChangeTheOutputAsTheySay) {
  Dirs d;
  const CodeImage codes = allCodes();
  writeCodeImage(d.in / "photo.png", codes);
  saveResponseCsv(d.in / "r.csv", powerResponse(3, 3.0));

  struct Case {
    std::string transfer, says;
    double (*want)(double);
  };
  const std::vector<Case> cases = {
      {"linear", "8-bit codes decoded as linear (given)", [](double v) { return v; }},
      {"gamma:2.2", "8-bit codes decoded as gamma 2.2 (given)",
       [](double v) { return std::pow(v, 2.2); }},
      {"srgb", "8-bit codes decoded as sRGB (given)", srgbToLinear},
      // exp(g(z) - g(255)) = ((z + 1) / 256)^3
      {d.input("r.csv"), "8-bit codes decoded as response " + d.input("r.csv"),
       [](double v) { return std::pow((std::round(v * 255) + 1) / 256.0, 3.0); }},
  };
  for (const Case& c : cases) {
    const auto r = runProbe({"convert", d.input("photo.png"), "--to", "latlong", "--input-transfer",
                             c.transfer, "-o", d.output("env.exr")});
    ASSERT_EQ(r.exitCode, 0) << c.transfer << ": " << r.err;
    EXPECT_TRUE(contains(r.out, c.says)) << r.out;
    expectDecoded(d.out / "env.exr", codes, c.want, c.transfer);
  }
}

TEST(TransferCli, SixteenBitFileThatSaysLinearIsReadAsLinear) {
  Dirs d;
  CodeImage codes = allCodes(16);
  writeCodeImage(d.in / "plain.png", codes);
  codes.attributes.set("oiio:ColorSpace", std::string("Linear"));
  writeCodeImage(d.in / "linear.png", codes);  // a gAMA chunk of 1.0

  auto r =
      runProbe({"convert", d.input("plain.png"), "--to", "latlong", "-o", d.output("plain.exr")});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "16-bit codes decoded as sRGB")) << r.out;
  expectDecoded(d.out / "plain.exr", codes, srgbToLinear, "16-bit plain.png");
  for (const char* name : {"linear.png"}) {
    r = runProbe({"convert", d.input(name), "--to", "latlong", "-o", d.output("linear.exr")});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_TRUE(contains(r.out, "16-bit codes decoded as linear (the file says"))
        << name << ": " << r.out;
    expectDecoded(
        d.out / "linear.exr", codes, [](double v) { return v; }, name);
  }
}

TEST(TransferCli, LdrOutputOfLdrInputKeepsItsCodes) {
  Dirs d;
  const CodeImage codes = allCodes();
  writeCodeImage(d.in / "photo.png", codes);
  saveResponseCsv(d.in / "r.csv", powerResponse(1, 2.0));
  for (const std::string& transfer :
       std::vector<std::string>{"", "srgb", "linear", "gamma:2.2", d.input("r.csv")}) {
    std::vector<std::string> args = {"convert", d.input("photo.png"), "--to", "latlong",
                                     "-o",      d.output("out.png")};
    if (!transfer.empty()) args.insert(args.end(), {"--input-transfer", transfer});
    const auto r = runProbe(args);
    ASSERT_EQ(r.exitCode, 0) << transfer << ": " << r.err;
    const CodeImage back = readCodeImage(d.out / "out.png");
    ASSERT_EQ(back.width, kW);
    ASSERT_EQ(back.height, kH);
    int changed = 0;
    for (std::size_t p = 0; p < codes.pixelCount(); ++p)
      for (int c = 0; c < 3; ++c)
        changed += back.code(p * back.channels + c) != codes.code(p * 3 + c);
    EXPECT_EQ(changed, 0) << "'" << transfer << "': samples whose code changed; " << r.out;
  }
}

TEST(TransferCli, SrgbCodesToLinearExrAndBackWithinOneLevel) {
  // Through a half EXR: its rounding moves a linear value by 2.4e-4 relative at most, under 0.03
  // of a code anywhere on the sRGB curve, so a code can only change where OCIO's value sits within
  // that of a rounding boundary (none do): within 1 level required, and all exact expected.
  Dirs d;
  const CodeImage codes = allCodes();
  writeCodeImage(d.in / "photo.png", codes);
  auto r =
      runProbe({"convert", d.input("photo.png"), "--to", "latlong", "-o", d.output("env.exr")});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  r = runProbe({"convert", d.output("env.exr"), "--to", "latlong", "-o", d.output("back.png")});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "  output     8-bit codes encoded as sRGB")) << r.out;
  const CodeImage back = readCodeImage(d.out / "back.png");
  int worst = 0, changed = 0;
  for (std::size_t p = 0; p < codes.pixelCount(); ++p)
    for (int c = 0; c < 3; ++c) {
      const int diff = std::abs(back.code(p * back.channels + c) - codes.code(p * 3 + c));
      worst = std::max(worst, diff);
      changed += diff != 0;
    }
  EXPECT_LE(worst, 1) << changed << " samples changed";
  EXPECT_EQ(changed, 0) << "worst " << worst;
}

TEST(TransferCli, BadTransferIsOneLineAndNoOutput) {
  Dirs d;
  writeCodeImage(d.in / "photo.png", allCodes());
  std::ofstream(d.in / "bad.csv") << "z,r,g,b\n0,1,2\n";
  struct Case {
    std::string transfer, says;
  };
  const std::vector<Case> cases = {
      {"foo",
       "--input-transfer 'foo': use srgb, linear, gamma:G (G from 0.1 to 10) or a response "
       "FILE.csv"},
      {"gamma:0", "--input-transfer 'gamma:0': the gamma must be from 0.1 to 10"},
      {"gamma:two", "--input-transfer 'gamma:two': gamma:G needs a number G"},
      {d.input("missing.csv"), "missing.csv"},
      {d.input("bad.csv"), "bad.csv"},
  };
  for (const Case& c : cases) {
    const auto r = runProbe({"convert", d.input("photo.png"), "--input-transfer", c.transfer, "-o",
                             d.output("env.exr"), "--to", "latlong"});
    EXPECT_EQ(r.exitCode, 1) << c.transfer << ": " << r.err;
    ASSERT_EQ(r.errLines().size(), 1u) << r.err;
    EXPECT_TRUE(contains(r.err, c.says)) << r.err;
    for (const auto& entry : fs::directory_iterator(d.out.path()))
      ADD_FAILURE() << "left behind: " << entry.path().filename() << " after " << r.err;
  }
}

TEST(TransferCli, FloatInputIsNotDecoded) {
  Dirs d;
  Image image(kW, kH, 3);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = 0.5f;
  writeImage(d.in / "env.exr", image);
  const auto r = runProbe({"convert", d.input("env.exr"), "--input-transfer", "gamma:2.2", "--to",
                           "latlong", "-o", d.output("out.exr")});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(contains(
      r.out, "  input      float data, not decoded (--input-transfer is for integer files)"))
      << r.out;
  const Image out = readImage(d.out / "out.exr");
  for (std::size_t p = 0; p < out.pixelCount(); ++p)
    ASSERT_EQ(out.pixels[p * out.channels], 0.5f) << p;
}

}  // namespace
}  // namespace probe
