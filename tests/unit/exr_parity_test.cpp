// OpenEXR files are read through OpenEXR itself (libprobe/src/core/exr_input.h) so that EXR jobs
// never open the OpenImageIO module. Nothing downstream may tell the difference: every EXR here,
// shared data and files made to cover OpenEXR's header variety, is described by both readers
// and the descriptions and pixels compared field by field.
#include <Imath/half.h>
#include <ImfBoxAttribute.h>
#include <ImfChannelList.h>
#include <ImfChannelListAttribute.h>
#include <ImfCompressionAttribute.h>
#include <ImfDoubleAttribute.h>
#include <ImfEnvmapAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfLineOrderAttribute.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputFile.h>
#include <ImfPartType.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfTiledOutputFile.h>
#include <ImfVecAttribute.h>
#include <gtest/gtest.h>

#include <string>
#include <variant>
#include <vector>

#include "core/exr_input.h"
#include "core/exr_output.h"
#include "core/file_prechecks.h"
#include "core/oiio_module.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "support/paths.h"
#include "support/spec_parity.h"
#include "support/temp_dir.h"

namespace probe {
namespace {
namespace fs = std::filesystem;

// Both readers on one file: the same description, and the same float pixels.
void expectParity(const fs::path& file) {
  SCOPED_TRACE(file.string());
  std::optional<detail::ExrInput> direct = detail::ExrInput::open(file);
  ASSERT_TRUE(direct) << "read through OpenEXR";
  std::string error;
  std::unique_ptr<detail::oiio::Input> oiio = detail::oiio::module().open(file.string(), error);
  ASSERT_TRUE(oiio) << error;
  const detail::oiio::Spec& a = direct->spec();
  const detail::oiio::Spec& b = oiio->spec();
  test::expectSameSpec(a, b, "OpenEXR");

  // Pixels: both decode the same values, or both fail (a truncated file). Not for hostile headers
  // that claim more than a real read's limits allow (refused before decoding there).
  const double samples = static_cast<double>(b.width) * b.height * b.channels;
  if (samples > 1 << 26) return;
  PixelBuffer mine;
  std::string myError;
  try {
    direct->readPixels(mine);
  } catch (const Error& e) {
    myError = e.what();
  }
  std::vector<float> theirs(static_cast<std::size_t>(b.width) * b.height * b.channels);
  const bool theyRead = oiio->readRows(0, b.height, PixelType::Float, theirs.data());
  ASSERT_EQ(myError.empty(), theyRead) << "OpenEXR: " << (myError.empty() ? "read" : myError)
                                       << "; OpenImageIO: " << (theyRead ? "read" : oiio->error());
  if (!theyRead) return;
  ASSERT_EQ(mine.size(), theirs.size());
  // OpenEXR's UINT channels (object ids) come through as their integer values, as they always
  // have in probe; OpenImageIO would normalise them by 2^32 - 1.
  if (a.pixelType == PixelType::UInt32)
    for (float& v : theirs) v = static_cast<float>(static_cast<double>(v) * 4294967295.0);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < mine.size(); ++i)
    differ += !(mine[i] == theirs[i] || (std::isnan(mine[i]) && std::isnan(theirs[i])));
  EXPECT_EQ(differ, 0u) << "of " << mine.size() << " samples";
}

// An EXR of 1.0 in every channel (and the channel's index in the first pixel), written by
// OpenEXR with whatever the header says.
void writeExr(const fs::path& file, Imf::Header header,
              const std::vector<std::pair<std::string, Imf::PixelType>>& channels,
              Imf::LevelMode levels = Imf::ONE_LEVEL) {
  for (const auto& [name, type] : channels) header.channels().insert(name, Imf::Channel(type));
  const Imath::Box2i w = header.dataWindow();
  const int width = w.max.x - w.min.x + 1, height = w.max.y - w.min.y + 1;
  // Each channel in its own type: OpenEXR's writer converts none.
  std::vector<std::vector<float>> floats;
  std::vector<std::vector<Imath::half>> halves;
  std::vector<std::vector<unsigned>> uints;
  floats.reserve(channels.size()), halves.reserve(channels.size()), uints.reserve(channels.size());
  Imf::FrameBuffer frame;
  const std::size_t n = static_cast<std::size_t>(width) * height;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    auto value = [&](std::size_t i) { return 0.25f * static_cast<float>((i + c) % 16); };
    const auto& [name, type] = channels[c];
    if (type == Imf::FLOAT) {
      floats.emplace_back(n);
      for (std::size_t i = 0; i < n; ++i) floats.back()[i] = value(i);
      frame.insert(name, Imf::Slice::Make(type, floats.back().data(), w, sizeof(float),
                                          sizeof(float) * width));
    } else if (type == Imf::HALF) {
      halves.emplace_back(n);
      for (std::size_t i = 0; i < n; ++i) halves.back()[i] = value(i);
      frame.insert(name, Imf::Slice::Make(type, halves.back().data(), w, sizeof(Imath::half),
                                          sizeof(Imath::half) * width));
    } else {
      uints.emplace_back(n);
      for (std::size_t i = 0; i < n; ++i) uints.back()[i] = static_cast<unsigned>((i + c) % 7);
      frame.insert(name, Imf::Slice::Make(type, uints.back().data(), w, sizeof(unsigned),
                                          sizeof(unsigned) * width));
    }
  }
  if (levels == Imf::ONE_LEVEL && !header.hasTileDescription()) {
    Imf::OutputFile out(file.c_str(), header);
    out.setFrameBuffer(frame);
    out.writePixels(height);
    return;
  }
  header.setTileDescription(Imf::TileDescription(8, 8, levels));
  Imf::TiledOutputFile out(file.c_str(), header);
  out.setFrameBuffer(frame);
  for (int l = 0; l < out.numLevels(); ++l)
    out.writeTiles(0, out.numXTiles(l) - 1, 0, out.numYTiles(l) - 1, l);
}

TEST(ExrHeaderParity, EveryExrInTheSharedDataAndSamples) {
  int files = 0;
  for (const fs::path& root : {test::sharedData(), fs::path(PROBE_SOURCE_DIR) / "samples"})
    for (const auto& entry : fs::recursive_directory_iterator(root))
      if (entry.is_regular_file() && entry.path().extension() == ".exr") {
        // Hostile files the prechecks refuse reach neither reader in a real read.
        try {
          detail::precheckImageFile(entry.path(), ReadLimits{});
        } catch (const Error&) {
          continue;
        }
        expectParity(entry.path());
        ++files;
      }
  EXPECT_GE(files, 8) << "the shared probes and the samples' EXRs";
}

TEST(ExrHeaderParity, ChannelOrderAlphaAndTypes) {
  test::TempDir dir;
  using C = std::vector<std::pair<std::string, Imf::PixelType>>;
  const Imf::Header h(12, 5);
  writeExr(dir / "y.exr", h, C{{"Y", Imf::HALF}});
  writeExr(dir / "rg.exr", h, C{{"R", Imf::HALF}, {"G", Imf::HALF}});
  writeExr(dir / "ya.exr", h, C{{"Y", Imf::FLOAT}, {"A", Imf::FLOAT}});
  writeExr(dir / "mixed.exr", h, C{{"R", Imf::HALF}, {"G", Imf::FLOAT}, {"B", Imf::HALF}});
  writeExr(dir / "uint.exr", h, C{{"id", Imf::UINT}});
  writeExr(dir / "layers.exr", h,
           C{{"B", Imf::HALF},
             {"G", Imf::HALF},
             {"R", Imf::HALF},
             {"diffuse.G", Imf::HALF},
             {"diffuse.R", Imf::HALF},
             {"diffuse.B", Imf::HALF},
             {"AR", Imf::HALF},
             {"Z", Imf::FLOAT},
             {"diffuse.A", Imf::HALF}});
  writeExr(dir / "xyz.exr", h,
           C{{"P.X", Imf::FLOAT},
             {"P.Y", Imf::FLOAT},
             {"P.Z", Imf::FLOAT},
             {"N.x", Imf::HALF},
             {"N.y", Imf::HALF},
             {"N.z", Imf::HALF},
             {"red", Imf::HALF},
             {"green", Imf::HALF},
             {"blue", Imf::HALF},
             {"alpha", Imf::HALF}});
  for (const char* name : {"y", "rg", "ya", "mixed", "uint", "layers", "xyz"})
    expectParity(dir / (std::string(name) + ".exr"));
}

TEST(ExrHeaderParity, AttributesWindowsAndTiles) {
  test::TempDir dir;
  using C = std::vector<std::pair<std::string, Imf::PixelType>>;
  const C rgb{{"R", Imf::HALF}, {"G", Imf::HALF}, {"B", Imf::HALF}};
  {
    Imf::Header h(16, 8);
    Imf::addEnvmap(h, Imf::ENVMAP_LATLONG);
    writeExr(dir / "latlong.exr", h, rgb);
  }
  {
    Imf::Header h(8, 48);
    Imf::addEnvmap(h, Imf::ENVMAP_CUBE);
    h.compression() = Imf::PIZ_COMPRESSION;
    writeExr(dir / "cube.exr", h, rgb);
  }
  {
    Imf::Header h(Imath::Box2i({-3, 5}, {12, 14}),
                  Imath::Box2i({-3, 5}, {12, 14}));  // origin off zero
    h.compression() = Imf::DWAA_COMPRESSION;
    h.dwaCompressionLevel() = 60.0f;
    Imf::addExpTime(h, 0.004f);
    Imf::addAperture(h, 5.6f);
    Imf::addIsoSpeed(h, 400.0f);
    Imf::addOwner(h, "owner");
    Imf::addComments(h, "comments");
    Imf::addCapDate(h, "2026:12:17 10:00:00");
    Imf::addXDensity(h, 300.0f);
    Imf::addWhiteLuminance(h, 100.0f);
    Imf::addChromaticities(h, Imf::Chromaticities());
    h.pixelAspectRatio() = 2.0f;
    h.lineOrder() = Imf::DECREASING_Y;
    h.setName("beauty");
    h.insert("probe:layout", Imf::StringAttribute("latlong"));
    h.insert("empty", Imf::StringAttribute(""));
    h.insert("count", Imf::IntAttribute(7));
    h.insert("scale", Imf::DoubleAttribute(2.5));
    h.insert("offset", Imf::V2fAttribute(Imath::V2f(1, 2)));
    writeExr(dir / "attributes.exr", h,
             C{{"R", Imf::FLOAT}, {"G", Imf::FLOAT}, {"B", Imf::FLOAT}, {"A", Imf::HALF}});
  }
  writeExr(dir / "tiled.exr", Imf::Header(20, 12), rgb, Imf::ONE_LEVEL);
  {
    Imf::Header h(20, 12);
    h.setTileDescription(Imf::TileDescription(8, 8, Imf::MIPMAP_LEVELS, Imf::ROUND_UP));
    writeExr(dir / "mipmap.exr", h, rgb, Imf::MIPMAP_LEVELS);
  }
  for (const char* name : {"latlong", "cube", "attributes", "tiled", "mipmap"})
    expectParity(dir / (std::string(name) + ".exr"));
}

// Files written by probe itself (through OpenImageIO's writer), with the attributes it sets.
TEST(ExrHeaderParity, ProbesOwnOutputs) {
  test::TempDir dir;
  Image image(9, 4, 4);
  for (std::size_t i = 0; i < image.pixels.size(); ++i)
    image.pixels[i] = 0.1f * static_cast<float>(i);
  image.attributes.set("textureformat", std::string("LatLong Environment"));
  image.attributes.set("probe:layout", std::string("latlong"));
  image.attributes.set("ExposureTime", 0.01f);
  image.attributes.set("FNumber", 8.0f);
  image.attributes.set("Exif:ISOSpeedRatings", 100);
  image.attributes.set("ImageDescription", std::string("a probe"));
  for (const char* compression : {"zip", "piz", "none", "dwab:45"}) {
    WriteOptions options;
    options.exrCompression = compression;
    options.exrPixelType = std::string(compression) == "none" ? PixelType::Float : PixelType::Half;
    const fs::path file = dir / (std::string(compression).substr(0, 4) + ".exr");
    writeImage(file, image, options);
    expectParity(file);
  }
}

// The files the OpenEXR reader leaves to OpenImageIO.
TEST(ExrHeaderParity, MultiPartLuminanceChromaAndSubsampledGoThroughOpenImageIO) {
  test::TempDir dir;
  {
    Imf::Header h(8, 8);
    h.channels().insert("Y", Imf::Channel(Imf::HALF));
    h.channels().insert("RY", Imf::Channel(Imf::HALF, 2, 2));
    h.channels().insert("BY", Imf::Channel(Imf::HALF, 2, 2));
    Imf::OutputFile out((dir / "yc.exr").c_str(), h);  // no pixels: the header is enough here
  }
  EXPECT_FALSE(detail::ExrInput::open(dir / "yc.exr"));
  {
    Imf::Header h(8, 8);
    h.channels().insert("R", Imf::Channel(Imf::HALF, 2, 2));
    Imf::OutputFile out((dir / "sub.exr").c_str(), h);
  }
  EXPECT_FALSE(detail::ExrInput::open(dir / "sub.exr"));
  {
    Imf::Header parts[2] = {Imf::Header(8, 8), Imf::Header(8, 8)};
    for (int i = 0; i < 2; ++i) {
      parts[i].setName(i == 0 ? "left" : "right");
      parts[i].setType(Imf::SCANLINEIMAGE);
      parts[i].channels().insert("R", Imf::Channel(Imf::HALF));
    }
    Imf::MultiPartOutputFile out((dir / "parts.exr").c_str(), parts, 2);
  }
  EXPECT_FALSE(detail::ExrInput::open(dir / "parts.exr"));
  EXPECT_TRUE(detail::ExrInput::open(test::sharedData() / "probes/latlong/city.exr"));
  Image rgb(8, 8, 3);
  writeImage(dir / "plain.png", rgb);
  EXPECT_FALSE(detail::ExrInput::open(dir / "plain.png")) << "not an EXR";
}

// The point of the OpenEXR reader: an EXR read (header and pixels) never opens the module, and a
// TIFF read does (PNGs: png_parity_test). In a fresh process each (a death test re-runs this
// program), since the module stays open once any earlier test in the same process opened it.
TEST(ExrHeaderParity, AnExrReadNeverOpensTheOpenImageIOModuleAndATiffReadDoes) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const fs::path exr = test::sharedData() / "probes/latlong/city.exr";
  EXPECT_EXIT(
      {
        const Image image = readImage(exr);
        std::exit(image.width == 512 && !detail::oiio::moduleLoaded() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
  test::TempDir dir;
  CodeImage tiff(4, 4, 3, 8);
  writeCodeImage(dir / "codes.tif", tiff);
  EXPECT_EXIT(
      {
        const Image image = readImage(dir / "codes.tif");
        std::exit(image.width == 4 && detail::oiio::moduleLoaded() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace probe

namespace probe {
namespace {

// What OpenEXR sees in a header, as text: every attribute's name, type and (for the types
// probe writes) value. capDate is the time of writing: only its presence is compared.
std::vector<std::string> headerText(const fs::path& file) {
  Imf::InputFile in(file.c_str());
  std::vector<std::string> lines;
  for (auto it = in.header().begin(); it != in.header().end(); ++it) {
    std::string line = std::string(it.name()) + " : " + it.attribute().typeName();
    const Imf::Attribute& a = it.attribute();
    if (std::string(it.name()) == "capDate") {
    } else if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&a)) {
      line += " = \"" + s->value() + "\"";
    } else if (const auto* i = dynamic_cast<const Imf::IntAttribute*>(&a)) {
      line += " = " + std::to_string(i->value());
    } else if (const auto* f = dynamic_cast<const Imf::FloatAttribute*>(&a)) {
      line += " = " + std::to_string(f->value());
    } else if (const auto* c = dynamic_cast<const Imf::CompressionAttribute*>(&a)) {
      line += " = " + std::to_string(static_cast<int>(c->value()));
    } else if (const auto* e = dynamic_cast<const Imf::EnvmapAttribute*>(&a)) {
      line += " = " + std::to_string(static_cast<int>(e->value()));
    } else if (const auto* l = dynamic_cast<const Imf::LineOrderAttribute*>(&a)) {
      line += " = " + std::to_string(static_cast<int>(l->value()));
    } else if (const auto* b = dynamic_cast<const Imf::Box2iAttribute*>(&a)) {
      line += " = " + std::to_string(b->value().min.x) + "," + std::to_string(b->value().min.y) +
              " " + std::to_string(b->value().max.x) + "," + std::to_string(b->value().max.y);
    } else if (const auto* ch = dynamic_cast<const Imf::ChannelListAttribute*>(&a)) {
      for (auto k = ch->value().begin(); k != ch->value().end(); ++k)
        line +=
            std::string(" ") + k.name() + "/" + std::to_string(static_cast<int>(k.channel().type));
    }
    lines.push_back(line);
  }
  return lines;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += "  " + l + "\n";
  return s;
}

// The same spec and rows through OpenEXR (probe's writer) and through OpenImageIO's: the same
// header, the same pixels.
void expectWriterParity(const fs::path& dir, const detail::oiio::Spec& spec,
                        const std::vector<float>& pixels) {
  const std::string what = spec.channelNames.size() == 0 ? "?" : spec.channelNames[0];
  const fs::path mine = dir / "mine.exr", theirs = dir / "theirs.exr";
  std::vector<std::uint16_t> halves(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) halves[i] = Imath::half(pixels[i]).bits();
  const std::size_t row = static_cast<std::size_t>(spec.width) * spec.channels;
  auto rows = [&](int y0, int) -> const void* {
    return spec.pixelType == PixelType::Half ? static_cast<const void*>(halves.data() + y0 * row)
                                             : static_cast<const void*>(pixels.data() + y0 * row);
  };
  detail::writeExr(mine, spec, rows);
  std::string error;
  auto out = detail::oiio::module().create(theirs.string(), error);
  ASSERT_TRUE(out) << error;
  ASSERT_TRUE(out->open(theirs.string(), spec)) << out->error();
  for (int y0 = 0; y0 < spec.height; y0 += 64)  // the bands image_io writes in
    ASSERT_TRUE(out->writeRows(y0, std::min(spec.height, y0 + 64), spec.pixelType, rows(y0, 0)))
        << out->error();
  ASSERT_TRUE(out->close()) << out->error();
  const auto a = headerText(mine), b = headerText(theirs);
  EXPECT_EQ(a, b) << "OpenEXR:\n" << joined(a) << "OpenImageIO:\n" << joined(b);
  const Image x = readImage(mine), y = readImage(theirs);
  EXPECT_EQ(x.pixels, y.pixels);
  EXPECT_EQ(x.channelNames, y.channelNames);
}

TEST(ExrWriterParity, TheSameHeaderAndPixelsAsOpenImageIOsWriter) {
  test::TempDir dir;
  detail::oiio::Spec spec;
  spec.width = 19;
  spec.height = 70;  // more than one 64-row band
  spec.channels = 4;
  spec.channelNames = {"R", "G", "B", "A"};
  spec.alphaChannel = 3;
  std::vector<float> pixels(static_cast<std::size_t>(spec.width) * spec.height * spec.channels);
  for (std::size_t i = 0; i < pixels.size(); ++i)
    pixels[i] = 0.37f * static_cast<float>(i % 101) - 3.0f;
  struct Case {
    const char* compression;
    PixelType type;
    std::vector<Attribute> attributes;
  };
  const std::vector<Case> cases = {
      {"zip", PixelType::Half, {}},
      {"piz", PixelType::Float, {}},
      {"zip", PixelType::Float, {{"textureformat", std::string("LatLong Environment")}}},
      {"piz",
       PixelType::Float,
       {{"textureformat", std::string("LatLong Environment")},
        {"probe:layout", std::string("latlong")}}},
      {"dwaa:45", PixelType::Half, {{"textureformat", std::string("CubeFace Environment")}}},
      {"dwab", PixelType::Half, {}},
      {"none",
       PixelType::Float,
       {{"ExposureTime", 0.01f},
        {"FNumber", 8},
        {"Exif:ISOSpeedRatings", 100},
        {"ImageDescription", std::string("d")},
        {"Copyright", std::string("c")},
        {"DateTime", std::string("2026:12:17 10:00:00")},
        {"XResolution", 300.0f},
        {"YResolution", 150.0f},
        {"oiio:ColorSpace", std::string("Linear")},
        {"oiio:subimagename", std::string("n")},
        {"png:gamma", 2.2f},
        {"probe:ballReflectance", 0.6f},
        {"envmap", std::string("not an envmap")},
        {"Software", std::string("probe")}}},
      {"rle", PixelType::Half, {{"PixelAspectRatio", 2}, {"ExposureTime", std::string("1/100")}}},
      {"b44a",
       PixelType::Half,
       {{"XResolution", 72.0f}, {"YResolution", 72.0f}, {"ResolutionUnit", std::string("cm")}}},
      {"zip:9", PixelType::Half, {{"openexr:dwaCompressionLevel", 80.0f}}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.compression);
    spec.pixelType = c.type;
    spec.attributes = c.attributes;
    spec.attributes.push_back({"compression", std::string(c.compression)});
    expectWriterParity(dir.path(), spec, pixels);
  }
  // One channel, and three.
  spec.channels = 1;
  spec.channelNames = {"Y"};
  spec.alphaChannel = -1;
  spec.attributes = {{"compression", std::string("zip")}};
  pixels.resize(static_cast<std::size_t>(spec.width) * spec.height);
  expectWriterParity(dir.path(), spec, pixels);
  spec.channels = 3;
  spec.channelNames = {"R", "G", "B"};
  pixels.resize(static_cast<std::size_t>(spec.width) * spec.height * 3);
  expectWriterParity(dir.path(), spec, pixels);
}

// writeImage's EXR output never opens the module either.
TEST(ExrWriterParity, AnExrWriteNeverOpensTheOpenImageIOModule) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  test::TempDir dir;
  const fs::path out = dir / "copy.exr";
  EXPECT_EXIT(
      {
        const Image image = readImage(test::sharedData() / "probes/latlong/city.exr");
        writeImage(out, image);
        std::exit(readImage(out).pixels == image.pixels && !detail::oiio::moduleLoaded() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace probe
