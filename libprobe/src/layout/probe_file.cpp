#include "probe/layout/probe_file.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "probe/ball/ball_attribute.h"
#include "probe/ball/ball_camera.h"
#include "probe/ball/find_ball.h"
#include "probe/core/error.h"
#include "probe/core/overloaded.h"

namespace probe {
namespace fs = std::filesystem;
namespace {

std::string sizeText(int w, int h) { return std::to_string(w) + " x " + std::to_string(h); }

void checkBall(const std::string& file, const Circle& ball, int w, int h) {
  char text[160];
  std::snprintf(text, sizeof text, "ball circle (%g, %g) radius %g", ball.cx, ball.cy, ball.radius);
  if (!(ball.radius >= 4))
    throw Error(file, std::string(text) + " is too small (radius under 4 pixels)");
  const double slack = 1.0;
  if (ball.cx - ball.radius < -slack || ball.cy - ball.radius < -slack ||
      ball.cx + ball.radius > w + slack || ball.cy + ball.radius > h + slack)
    throw Error(file, std::string(text) + " lies outside the " + sizeText(w, h) + " image");
}

// The ball's camera and reflectance, set in the geometry (ProbeLoadOptions' rule); returns the
// description for LoadedProbe::ballModel.
std::string resolveBallModel(const Image& image, LayoutGeometry& g, const ProbeLoadOptions& o,
                             const std::string& input) {
  auto fileNumber = [&](const char* key) -> std::optional<double> {
    const std::optional<std::string> value = image.attributes.string(key);
    if (!value) return std::nullopt;
    char* end = nullptr;
    const double v = std::strtod(value->c_str(), &end);
    if (end == value->c_str() || *end != '\0' || !std::isfinite(v))
      throw Error(input, std::string("has a malformed ") + key + " attribute '" + *value + "'");
    return v;
  };
  auto validDistance = [](double d) { return d == 0 || (d > 0.5 && d <= 1e6); };
  auto validReflectance = [](double r) { return r > 0 && r <= 1; };
  if (o.ballDistance && !validDistance(*o.ballDistance))
    throw Error(
        input,
        "a ball distance of " + std::to_string(*o.ballDistance) +
            " diameters: the camera is more than 0.5 (outside the ball) and at most 1e6 away");
  if (o.ballReflectance && !validReflectance(*o.ballReflectance))
    throw Error(input, "a ball reflectance of " + std::to_string(*o.ballReflectance) +
                           ": it is above 0 and at most 1");
  const std::optional<double> fileReflectance = fileNumber("probe:ballReflectance");
  const std::optional<double> fileDistance = fileNumber("probe:ballDistance");
  if (fileReflectance && !validReflectance(*fileReflectance))
    throw Error(input, "has a probe:ballReflectance attribute outside (0, 1]");
  if (fileDistance && !validDistance(*fileDistance))
    throw Error(input, "has a probe:ballDistance attribute outside 0.5 .. 1e6 (0: orthographic)");
  char text[200];
  std::string source;
  if (o.ballDistance) {
    g.ballDistance = *o.ballDistance;
    source = *o.ballDistance == 0 ? "--ball-distance 0" : "given: --ball-distance";
  } else if (fileDistance) {
    g.ballDistance = *fileDistance;
    source = "the file's probe:ballDistance";
  } else if (const auto exif = ballDistanceFromExif(image.attributes, g.width, g.height, g.disc)) {
    g.ballDistance = exif->diameters;
    source = exif->source;
  } else {
    g.ballDistance = 0;
    source = "no distance given: --ball-distance";
  }
  if (g.ballDistance > 0)
    std::snprintf(text, sizeof text, "perspective, camera at %.1f ball diameters (%s)",
                  g.ballDistance, source.c_str());
  else
    std::snprintf(text, sizeof text, "orthographic (%s)", source.c_str());
  std::string model = text;
  const bool fromFile = !o.ballReflectance && fileReflectance;
  g.ballReflectance = o.ballReflectance ? *o.ballReflectance
                      : fromFile        ? *fileReflectance
                                        : kPolishedSteelReflectance;
  std::snprintf(text, sizeof text, "; reflectance %.2f divided out%s%s", g.ballReflectance,
                g.ballReflectance < 1
                    ? " (Schlick's Fresnel rise to 1 at the rim; --ball-reflectance 1: none)"
                    : "",
                fromFile ? " (the file's probe:ballReflectance)" : "");
  return model + text;
}

}  // namespace

std::string lowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

std::optional<Layout> layoutOf(ProbeFormat format) {
  switch (format) {
    case ProbeFormat::LatLong:
      return Layout::LatLong;
    case ProbeFormat::Angular:
      return Layout::Angular;
    case ProbeFormat::MirrorBall:
      return Layout::MirrorBall;
    case ProbeFormat::VCross:
      return Layout::VCross;
    case ProbeFormat::HCross:
      return Layout::HCross;
    case ProbeFormat::Cube:
      return Layout::Cube;
    case ProbeFormat::HStrip:
      return Layout::HStrip;
    case ProbeFormat::Faces:
    case ProbeFormat::Ktx2:
      break;
  }
  return std::nullopt;
}

ProbeFormat formatOf(Layout layout) {
  switch (layout) {
    case Layout::LatLong:
      return ProbeFormat::LatLong;
    case Layout::Angular:
      return ProbeFormat::Angular;
    case Layout::MirrorBall:
      return ProbeFormat::MirrorBall;
    case Layout::VCross:
      return ProbeFormat::VCross;
    case Layout::HCross:
      return ProbeFormat::HCross;
    case Layout::Cube:
      return ProbeFormat::Cube;
    case Layout::HStrip:
      return ProbeFormat::HStrip;
  }
  assert(false && "a Layout with no ProbeFormat");
  return ProbeFormat::LatLong;
}

std::optional<ProbeFormat> parseProbeFormat(std::string_view name) {
  if (name == "faces") return ProbeFormat::Faces;
  if (name == "ktx2") return ProbeFormat::Ktx2;
  if (name == "vstrip") return ProbeFormat::Cube;
  if (auto l = parseLayout(name)) return formatOf(*l);
  return std::nullopt;
}

std::string probeFormatName(ProbeFormat format) {
  if (auto layout = layoutOf(format)) return std::string(layoutName(*layout));
  return format == ProbeFormat::Faces ? "faces" : "ktx2";
}

std::string probeFormatChoices() {
  constexpr ProbeFormat kAll[] = {
      ProbeFormat::LatLong, ProbeFormat::Angular, ProbeFormat::MirrorBall,
      ProbeFormat::VCross,  ProbeFormat::HCross,  ProbeFormat::Cube,
      ProbeFormat::HStrip,  ProbeFormat::Faces,   ProbeFormat::Ktx2};
  std::string text;
  const std::size_t n = std::size(kAll);
  for (std::size_t i = 0; i < n; ++i)
    text += (i == 0 ? "" : i + 1 == n ? " or " : ", ") + probeFormatName(kAll[i]);
  return text;
}

Environment LoadedProbe::environment() const {
  Environment env = std::visit(Overloaded{[](const LayoutImageProbe& probe) {
                                            return Environment(probe.image, probe.geometry);
                                          },
                                          [](const Cubemap& cube) { return Environment(cube); }},
                               source);
  env.prepared = true;
  return env;
}

int LoadedProbe::defaultFaceSize() const { return probe::defaultFaceSize(environment()); }

std::string LoadedProbe::describe() const {
  const auto* probe = std::get_if<LayoutImageProbe>(&source);
  if (!probe) return probeFormatName(format) + " " + std::to_string(std::get<Cubemap>(source).size);
  const Image& image = probe->image;
  const LayoutGeometry& geometry = probe->geometry;
  std::string out = probeFormatName(format) + " " + sizeText(image.width, image.height);
  if (format == ProbeFormat::MirrorBall &&
      (geometry.disc.cx != 0.5 * image.width || geometry.disc.cy != 0.5 * image.height ||
       geometry.disc.radius != 0.5 * std::min(image.width, image.height))) {
    char text[96];
    std::snprintf(text, sizeof text, " (ball at %.1f, %.1f, radius %.1f)", geometry.disc.cx,
                  geometry.disc.cy, geometry.disc.radius);
    out += text;
  }
  if (geometry.openexrLatLong) out += " (OpenEXR envmap convention)";
  return out;
}

LoadedProbe loadProbe(const std::string& input, const ProbeLoadOptions& options, int threads) {
  LoadedProbe probe;
  std::optional<ProbeFormat> format = options.format;
  if (!format) {
    if (isFacePattern(input))
      format = ProbeFormat::Faces;
    else if (lowerExtension(input) == ".ktx2" || (fs::is_regular_file(input) && isKtx2File(input)))
      format = ProbeFormat::Ktx2;
  }
  if (format == ProbeFormat::Faces || format == ProbeFormat::Ktx2) {
    Cubemap& cube = probe.source.emplace<Cubemap>();
    if (format == ProbeFormat::Faces) {
      cube = readCubeFaces(input, options.limits);
      probe.reason = "six face files";
    } else {
      cube = readKtx2(input, options.limits);
      probe.reason = "KTX2 cube map";
    }
    probe.format = *format;
    if (format == ProbeFormat::Faces) {
      for (CubeFace f : kCubeFaces) {
        const ImageHeader header = readImageHeader(facePath(input, f), options.limits);
        const InputTransfer done = decodeInputTransfer(cube.face(f), header, options.transfer);
        if (f == CubeFace::PosX) probe.transfer = done;
      }
    } else {
      probe.transfer.requested = options.transfer.has_value();  // KTX2: half or float
    }
    for (Image& face : cube.faces)
      prepareSource(face, LayoutGeometry{}, options.invalid, &probe.report, threads);
    return probe;
  }

  LayoutImageProbe& loaded = probe.source.emplace<LayoutImageProbe>();
  ImageHeader header;
  loaded.image = readImage(input, header, options.limits);
  probe.transfer = decodeInputTransfer(loaded.image, header, options.transfer);
  const Image& image = loaded.image;
  Layout layout = Layout::LatLong;
  if (format) {
    layout = *layoutOf(*format);
    probe.reason = "given";
  } else {
    const LayoutGuess guess = detectLayout(image);
    if (guess.layout) {
      layout = *guess.layout;
      probe.reason = guess.reason;
    } else if (guess.ambiguous() && options.ball) {
      layout = Layout::MirrorBall;
      probe.reason = "ball circle given";
    } else if (guess.ambiguous()) {
      throw Error(input,
                  "square image, and its content does not decide between an angular map and a "
                  "mirror ball (" +
                      guess.reason + ")",
                  ErrorTopic::DiscLayout);
    } else {
      throw Error(
          input,
          sizeText(image.width, image.height) + " matches no probe layout (" + guess.reason + ")",
          ErrorTopic::SourceLayout);
    }
  }
  probe.format = formatOf(layout);
  LayoutGeometry& geometry = loaded.geometry;
  try {
    if (layout == Layout::MirrorBall) {
      geometry.layout = Layout::MirrorBall;
      geometry.width = image.width;
      geometry.height = image.height;
      const auto written = image.attributes.string(kBallAttribute);
      if (options.ball) {
        checkBall(input, *options.ball, image.width, image.height);
        geometry.disc = *options.ball;
      } else if (written) {
        const auto circle = parseBallAttribute(*written);
        if (!circle)
          throw Error(input,
                      std::string(kBallAttribute) + " attribute '" + *written + "' is not cx,cy,r");
        checkBall(input, *circle, image.width, image.height);
        geometry.disc = *circle;
        probe.reason += "; ball circle from the file's probe:ball attribute";
      } else if (image.width == image.height) {
        // A square crop is a hint, not a measurement: the ball is searched for there too, and the
        // inscribed circle kept only where no ball convinces, or the one found is not a crop's
        // (within a tenth of the inscribed circle's radius of it): a ball rendered to fill its
        // square shows no rim inside it.
        const Circle inscribed{0.5 * image.width, 0.5 * image.height, 0.5 * image.width};
        geometry.disc = inscribed;
        try {
          const BallFit fit = locateMirrorBall(image, input);
          const double tenth = 0.1 * inscribed.radius;
          if (std::hypot(fit.circle.cx - inscribed.cx, fit.circle.cy - inscribed.cy) <= tenth &&
              std::abs(fit.circle.radius - inscribed.radius) <= tenth) {
            geometry.disc = fit.circle;
            probe.reason += "; " + describe(fit);
          } else {
            probe.reason += "; the square's inscribed circle (the circle found, " + describe(fit) +
                            ", is not a crop's ball)";
          }
        } catch (const Error& e) {
          if (e.topic() != ErrorTopic::MirrorBallCircle) throw;
          probe.reason += "; the square's inscribed circle (no rim found inside it)";
        }
      } else {
        const BallFit fit = locateMirrorBall(image, input);
        geometry.disc = fit.circle;
        probe.reason += "; " + describe(fit);
      }
      probe.ballModel = resolveBallModel(image, geometry, options, input);
    } else {
      if (options.ball)
        throw Error("a ball circle is for mirror balls only", ErrorTopic::BallCircle);
      geometry = LayoutGeometry::of(layout, image.width, image.height);
    }
  } catch (const Error& e) {
    if (!e.file().empty()) throw;
    throw Error(input, e.problem());
  }
  if (layout == Layout::LatLong) {
    const auto textureFormat = image.attributes.string("textureformat");
    geometry.openexrLatLong = textureFormat && *textureFormat == "LatLong Environment";
  }
  prepareSource(loaded.image, geometry, options.invalid, &probe.report, threads);
  return probe;
}

void checkBallOptions(const std::string& input, const LoadedProbe& probe,
                      const ProbeLoadOptions& options) {
  if (probe.ballModel.empty() && (options.ballDistance || options.ballReflectance))
    throw Error(input, "is a " + probe.describe() +
                           "; --ball-distance and --ball-reflectance are for mirror balls");
}

ProbeFormat outputFormatFor(const std::string& output, const std::optional<ProbeFormat>& requested,
                            const std::optional<ProbeFormat>& unsaid) {
  const bool pattern = isFacePattern(output);
  const std::string ext = lowerExtension(output);
  ProbeFormat format = ProbeFormat::LatLong;
  if (requested) {
    format = *requested;
  } else if (pattern) {
    format = ProbeFormat::Faces;
  } else if (ext == ".ktx2") {
    format = ProbeFormat::Ktx2;
  } else if (unsaid) {
    format = *unsaid;
  } else {
    throw Error(output,
                "the extension does not say which layout to write (latlong, angular, mirrorball, "
                "vcross, hcross, cube, hstrip, faces, ktx2)",
                ErrorTopic::TargetLayout);
  }
  if (format == ProbeFormat::Faces && !pattern)
    throw Error(output, "faces are written to a pattern holding {face}, e.g. sky_{face}.exr");
  if (format != ProbeFormat::Faces && pattern)
    throw Error(output, "{face} patterns are for face files", ErrorTopic::TargetLayout);
  if (format == ProbeFormat::Ktx2 && ext != ".ktx2")
    throw Error(output, "a KTX2 cube map is written as .ktx2");
  if (format != ProbeFormat::Ktx2 && ext == ".ktx2")
    throw Error(output, ".ktx2 holds cube maps only", ErrorTopic::TargetLayout);
  if (format == ProbeFormat::Cube && ext != ".exr")
    throw Error(output, "cube (an OpenEXR envmap) is written as .exr");
  if (format != ProbeFormat::Ktx2) {
    const auto& known = imageOutputExtensions();
    const std::string faceExt =
        lowerExtension(pattern ? facePath(output, CubeFace::PosX) : fs::path(output));
    if (std::find(known.begin(), known.end(), faceExt) == known.end())
      throw Error(output, "unknown output format '" + faceExt + "'");
  }
  return format;
}

namespace {

// The transfer 8-bit outputs (PNG, JPEG) of `probe` are encoded with: the one its codes were
// decoded with, so that codes come back unchanged where nothing is resampled (sRGB for a 16-bit
// response, which has no 8-bit inverse); sRGB for float sources.
TransferSpec ldrOutputTransfer(const LoadedProbe& probe) {
  const InputTransfer& in = probe.transfer;
  if (!in.decoded || (in.spec.kind == TransferSpec::Kind::Response && in.bits != 8))
    return TransferSpec{};
  return in.spec;
}

}  // namespace

SavedProbe saveProbe(const LoadedProbe& probe, const std::string& output,
                     const ProbeSaveOptions& options, int threads) {
  SavedProbe saved;
  saved.format = outputFormatFor(output, options.format);
  const std::optional<Layout> layout = layoutOf(saved.format);  // nothing: faces, KTX2
  const Environment env = probe.environment();
  const bool cubeOut = !layout || isCubeLayout(*layout);
  int face = probe.defaultFaceSize();
  std::array<int, 2> size{};
  if (options.size) {
    const int n = *options.size;
    if (n < 2 || n > 16384)
      throw Error(output, "the output size must be 2 .. 16384", ErrorTopic::OutputSize);
    if (cubeOut) {
      face = n;
    } else if (layout == Layout::LatLong) {
      if (n % 2) throw Error(output, "a lat-long's width must be even", ErrorTopic::OutputSize);
      size = {n, n / 2};
    } else {
      size = {n, n};
    }
  }
  if (cubeOut) {
    if (layout == Layout::Cube) face = std::max(face, 2);
    size = layoutSizeForFace(layout.value_or(Layout::HStrip), face);
    saved.faceSize = face;
  } else if (!options.size) {
    size = layoutSizeForFace(*layout, face);
  }
  WriteOptions write;
  write.exrPixelType = options.float32 ? PixelType::Float : PixelType::Half;
  write.exrCompression = options.exrCompression;
  write.keepAttributes = true;
  write.ldrTransfer = ldrOutputTransfer(probe);
  {
    const std::string ext =
        lowerExtension(isFacePattern(output) ? facePath(output, CubeFace::PosX) : fs::path(output));
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") saved.ldrTransfer = write.ldrTransfer;
  }

  if (saved.format == ProbeFormat::Ktx2 && !options.mipmaps) {
    // Face by face through one reused buffer: no whole cube map in memory.
    FaceConverter converter(env, face, options.convert, &saved.report, threads);
    Ktx2Writer writer(output, face, options.float32);
    Image buffer;
    for (CubeFace f : kCubeFaces) {
      converter.convert(f, buffer);
      writer.writeFace(buffer);
    }
    saved.clampedSamples = writer.commit().clampedSamples;
    saved.width = saved.height = face;
    return saved;
  }
  if (!layout) {  // faces, or KTX2 with mip levels
    const Cubemap cube = convertToCubemap(env, face, options.convert, &saved.report, threads);
    saved.width = saved.height = face;
    if (saved.format == ProbeFormat::Ktx2) {
      Ktx2Options ktx;
      ktx.float32 = options.float32;
      ktx.mipmaps = options.mipmaps;
      saved.clampedSamples = writeKtx2(output, cube, ktx, threads).clampedSamples;
      saved.levels = options.mipmaps ? static_cast<int>(std::floor(std::log2(face))) + 1 : 1;
    } else {
      saved.clampedSamples = writeCubeFaces(output, cube, write, threads).clampedSamples;
    }
    return saved;
  }
  if (options.mipmaps)
    throw Error(output, "mip levels are written to KTX2 only", ErrorTopic::Mipmaps);
  LayoutGeometry target = LayoutGeometry::of(*layout, size[0], size[1]);
  if (*layout == Layout::MirrorBall) target.ballDistance = options.ballDistance;
  Image image = convertLayout(env, target, options.convert, &saved.report, threads);
  image.attributes.set("probe:layout", std::string(layoutName(*layout)));
  if (*layout == Layout::MirrorBall) {
    // What the written ball holds, for a later read: an ideal mirror (no reflectance to divide
    // out, unlike a photograph of a steel ball) seen from this distance (0: orthographic).
    image.attributes.set("probe:ballReflectance", std::string("1"));
    image.attributes.set("probe:ballDistance", std::to_string(options.ballDistance));
  }
  saved.width = image.width;
  saved.height = image.height;
  saved.clampedSamples = writeImage(output, image, write, threads).clampedSamples;
  return saved;
}

}  // namespace probe
