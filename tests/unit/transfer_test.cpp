// Transfer decode and encode of integer codes (probe/core/transfer.h): the spec parser, the
// curves against independent formulas, exact code round trips, the default from metadata, and
// the 8-bit writer's encoding.
#include "probe/core/transfer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "probe/assemble/response.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

namespace fs = std::filesystem;

// IEC 61966-2-1's decode, written here as the independent reference.
double srgbToLinear(double v) {
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

// OpenColorIO's sRGB is the continuous form of the curve (break and slope solved from gamma 2.4
// and offset 0.055: slope 12.923 instead of 12.92), which differs from the standard's rounded
// constants by 2.4e-4 relative at most (in the linear toe); float evaluation adds ~1e-7.
constexpr double kSrgbRelTol = 5e-4;

TEST(TransferSpec, ParsesEveryFormAndRefusesTheRest) {
  EXPECT_EQ(parseTransferSpec("srgb").kind, TransferSpec::Kind::Srgb);
  EXPECT_EQ(parseTransferSpec("sRGB").kind, TransferSpec::Kind::Srgb);
  EXPECT_EQ(parseTransferSpec("linear").kind, TransferSpec::Kind::Linear);
  const TransferSpec g = parseTransferSpec("gamma:2.2");
  EXPECT_EQ(g.kind, TransferSpec::Kind::Gamma);
  EXPECT_DOUBLE_EQ(g.gamma, 2.2);
  const TransferSpec r = parseTransferSpec("dir/r.csv");
  EXPECT_EQ(r.kind, TransferSpec::Kind::Response);
  EXPECT_EQ(r.response, fs::path("dir/r.csv"));
  for (const char* bad : {"foo", "", "gamma:", "gamma:0", "gamma:-1", "gamma:x", "gamma:2.2x",
                          "gamma:nan", "gamma:inf", "gamma:11", ".csv", "srgb2"}) {
    try {
      parseTransferSpec(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(std::string("'") + bad + "'"), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

TEST(TransferCurve, SrgbDecodeMatchesTheStandardAndEveryCodeRoundTrips) {
  for (int maxCode : {255, 65535}) {
    const TransferCurve curve(TransferSpec{}, maxCode, 3);
    double worst = 0;
    int worstCode = 0;
    for (int c = 0; c <= maxCode; ++c) {
      const double want = srgbToLinear(static_cast<double>(c) / maxCode);
      const double got = curve.decode(0, c);
      const double rel = std::abs(got - want) / std::max(want, 1e-12);
      if (rel > worst) worst = rel, worstCode = c;
      ASSERT_EQ(curve.encode(1, static_cast<float>(got)), c)
          << "code " << c << " of " << maxCode << " decoded to " << got;
    }
    EXPECT_LE(worst, kSrgbRelTol) << "max code " << maxCode << ": worst at code " << worstCode;
    EXPECT_EQ(curve.decode(0, 0), 0.0f);
    EXPECT_EQ(curve.decode(0, maxCode), 1.0f);
  }
}

TEST(TransferCurve, EncodeRoundsInTheEncodedDomain) {
  // Any linear value goes to the code nearest its standard sRGB encoding: within half a code
  // (plus the tolerance of OCIO's continuous curve near a rounding boundary: 1e-3 of a code).
  const TransferCurve curve(TransferSpec{}, 255, 1);
  auto encode = [](double l) {
    return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1 / 2.4) - 0.055;
  };
  for (int i = 0; i <= 10000; ++i) {
    const double l = i / 10000.0;
    const double exact = 255 * encode(l);
    const int got = curve.encode(0, static_cast<float>(l));
    EXPECT_LE(std::abs(got - exact), 0.5 + 0.02) << "linear " << l;
  }
  EXPECT_EQ(curve.encode(0, -1.0f), 0);
  EXPECT_EQ(curve.encode(0, 2.0f), 255);
  EXPECT_EQ(curve.encode(0, std::nanf("")), 0);
}

TEST(TransferCurve, LinearAndGammaAreWhatTheySay) {
  TransferSpec linear;
  linear.kind = TransferSpec::Kind::Linear;
  TransferSpec gamma = parseTransferSpec("gamma:1.8");
  const TransferCurve l(linear, 255, 3), g(gamma, 255, 3);
  for (int c = 0; c <= 255; ++c) {
    const double v = c / 255.0;
    EXPECT_NEAR(l.decode(0, c), v, 1e-7) << c;
    // Float evaluation of pow: 1e-6 relative.
    EXPECT_NEAR(g.decode(2, c), std::pow(v, 1.8), 1e-6 * std::pow(v, 1.8) + 1e-9) << c;
    EXPECT_EQ(l.encode(0, l.decode(0, c)), c);
    EXPECT_EQ(g.encode(0, g.decode(0, c)), c);
  }
}

TEST(TransferCurve, ResponseFileIsExpOfGTopCodeOne) {
  test::TempDir dir;
  ResponseCurve r;
  r.bits = 8;
  r.logExposure.assign(3, std::vector<double>(256));
  for (int c = 0; c < 3; ++c)
    for (int z = 0; z < 256; ++z)
      r.logExposure[c][z] = 3.0 * std::log((z + 1.0) / 128.0) + c;  // channel offsets
  saveResponseCsv(dir / "r.csv", r);
  TransferSpec spec = parseTransferSpec((dir / "r.csv").string());
  const TransferCurve curve(spec, 255, 3);
  for (int c = 0; c < 3; ++c)
    for (int z = 0; z < 256; ++z) {
      const double want = std::pow((z + 1.0) / 256.0, 3.0);  // exp(g(z) - g(255))
      EXPECT_NEAR(curve.decode(c, z), want, 1e-5 * want) << "channel " << c << " code " << z;
      EXPECT_EQ(curve.encode(c, curve.decode(c, z)), z);
    }
  // Wrong depth or too few channels: one line naming the file.
  EXPECT_THROW(TransferCurve(spec, 65535, 3), Error);
  EXPECT_THROW(TransferCurve(spec, 255, 4), Error);
  spec.response = dir / "missing.csv";
  try {
    TransferCurve(spec, 255, 3);
    ADD_FAILURE() << "read a missing file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.csv"), std::string::npos) << e.what();
  }
}

TEST(TransferDefault, FromTheFilesMetadata) {
  ImageHeader h;
  h.pixelType = PixelType::UInt16;
  EXPECT_EQ(defaultTransfer(h).kind, TransferSpec::Kind::Srgb);
  for (const char* linear : {"Linear", "linear", "lin_rec709", "scene_linear", "Gamma1.0"}) {
    h.attributes.set("oiio:ColorSpace", std::string(linear));
    EXPECT_EQ(defaultTransfer(h).kind, TransferSpec::Kind::Linear) << linear;
  }
  h.attributes.set("oiio:ColorSpace", std::string("Gamma2.2"));
  EXPECT_EQ(defaultTransfer(h).kind, TransferSpec::Kind::Gamma);
  EXPECT_DOUBLE_EQ(defaultTransfer(h).gamma, 2.2);
  h.attributes.set("oiio:ColorSpace", std::string("sRGB"));
  EXPECT_EQ(defaultTransfer(h).kind, TransferSpec::Kind::Srgb);
}

TEST(TransferIo, EightBitFileDecodesAndWritesBackTheSameCodes) {
  // Every code in every channel, plus an alpha channel that must stay linear.
  test::TempDir dir;
  CodeImage codes(256, 3, 4, 8);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 256; ++x) {
      uint16_t* p = codes.pixel(x, y);
      p[0] = static_cast<uint16_t>(x), p[1] = static_cast<uint16_t>(255 - x),
      p[2] = static_cast<uint16_t>((x * 7) % 256);
      p[3] = static_cast<uint16_t>(x);
    }
  writeCodeImage(dir / "in.png", codes);
  for (const char* text : {"srgb", "linear", "gamma:2.6"}) {
    ImageHeader header;
    Image image = readImage(dir / "in.png", header);
    const TransferSpec spec = parseTransferSpec(text);
    const InputTransfer done = decodeInputTransfer(image, header, spec);
    ASSERT_TRUE(done.decoded);
    EXPECT_EQ(done.bits, 8);
    const TransferCurve curve(spec, 255, 3);
    for (int x = 0; x < 256; ++x) {
      EXPECT_EQ(image.at(x, 0, 0), curve.decode(0, x)) << text << " code " << x;
      EXPECT_FLOAT_EQ(image.at(x, 0, 3), x / 255.0f) << "alpha is not decoded";
    }
    WriteOptions write;
    write.ldrTransfer = spec;
    writeImage(dir / "out.png", image, write);
    const CodeImage back = readCodeImage(dir / "out.png");
    ASSERT_EQ(back.sampleCount(), codes.sampleCount());
    int differ = 0;
    for (std::size_t i = 0; i < back.sampleCount(); ++i) differ += back.code(i) != codes.code(i);
    EXPECT_EQ(differ, 0) << text << ": samples whose code changed";
    // The file says what it holds: read back with the default, it decodes the same.
    ImageHeader againHeader;
    Image again = readImage(dir / "out.png", againHeader);
    const InputTransfer redone = decodeInputTransfer(again, againHeader, std::nullopt);
    EXPECT_EQ(redone.spec.kind, spec.kind) << text << ": " << redone.reason;
    // PNG's gAMA chunk holds 1/G in units of 1e-5.
    if (spec.kind == TransferSpec::Kind::Gamma) {
      EXPECT_NEAR(redone.spec.gamma, spec.gamma, 1e-3) << redone.reason;
    }
  }
}

TEST(TransferIo, FloatFilesAreNeverDecoded) {
  test::TempDir dir;
  Image image(4, 2, 3);
  for (std::size_t i = 0; i < image.pixels.size(); ++i)
    image.pixels[i] = 0.25f * static_cast<float>(i);
  writeImage(dir / "f.exr", image);
  ImageHeader header;
  Image read = readImage(dir / "f.exr", header);
  const InputTransfer done = decodeInputTransfer(read, header, parseTransferSpec("gamma:2"));
  EXPECT_FALSE(done.decoded);
  EXPECT_EQ(read.pixels, image.pixels);
}

}  // namespace
}  // namespace probe
