#include "probe/layout/probe_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "probe/core/error.h"

namespace probe {
namespace fs = std::filesystem;
namespace {

std::string lowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

std::string sizeText(int w, int h) { return std::to_string(w) + " x " + std::to_string(h); }

void checkBall(const std::string& file, const Circle& ball, int w, int h) {
  char text[160];
  std::snprintf(text, sizeof text, "ball circle (%g, %g) radius %g", ball.cx, ball.cy, ball.radius);
  if (!(ball.radius >= 4)) throw Error(file, std::string(text) + " is too small (radius under 4 pixels)");
  const double slack = 1.0;
  if (ball.cx - ball.radius < -slack || ball.cy - ball.radius < -slack || ball.cx + ball.radius > w + slack ||
      ball.cy + ball.radius > h + slack)
    throw Error(file, std::string(text) + " lies outside the " + sizeText(w, h) + " image");
}

}  // namespace

std::optional<ProbeKind> parseProbeKind(const std::string& name) {
  if (name == "faces") return ProbeKind{ProbeForm::Faces, Layout::Cube};
  if (name == "ktx2") return ProbeKind{ProbeForm::Ktx2, Layout::Cube};
  if (name == "vstrip") return ProbeKind{ProbeForm::Image, Layout::Cube};
  if (auto l = parseLayout(name)) return ProbeKind{ProbeForm::Image, *l};
  return std::nullopt;
}

std::string probeKindName(const ProbeKind& kind) {
  switch (kind.form) {
    case ProbeForm::Faces: return "faces";
    case ProbeForm::Ktx2: return "ktx2";
    case ProbeForm::Image: break;
  }
  return std::string(layoutName(kind.layout));
}

Environment LoadedProbe::environment() const {
  Environment env = kind.form == ProbeForm::Image ? Environment(image, geometry) : Environment(cube);
  env.prepared = true;
  return env;
}

int LoadedProbe::defaultFaceSize() const { return probe::defaultFaceSize(environment()); }

std::string LoadedProbe::describe() const {
  if (kind.form != ProbeForm::Image) return probeKindName(kind) + " " + std::to_string(cube.size);
  std::string out = probeKindName(kind) + " " + sizeText(image.width, image.height);
  if (kind.layout == Layout::MirrorBall &&
      (geometry.disc.cx != 0.5 * image.width || geometry.disc.cy != 0.5 * image.height ||
       geometry.disc.radius != 0.5 * std::min(image.width, image.height))) {
    char text[96];
    std::snprintf(text, sizeof text, " (ball at %.1f, %.1f, radius %.1f)", geometry.disc.cx, geometry.disc.cy,
                  geometry.disc.radius);
    out += text;
  }
  if (geometry.openexrLatLong) out += " (OpenEXR envmap convention)";
  return out;
}

LoadedProbe loadProbe(const std::string& input, const ProbeLoadOptions& options) {
  LoadedProbe probe;
  ProbeKind kind;
  if (options.kind) {
    kind = *options.kind;
  } else if (isFacePattern(input)) {
    kind = {ProbeForm::Faces, Layout::Cube};
  } else if (lowerExtension(input) == ".ktx2" || (fs::is_regular_file(input) && isKtx2File(input))) {
    kind = {ProbeForm::Ktx2, Layout::Cube};
  }
  if (kind.form == ProbeForm::Faces) {
    probe.cube = readCubeFaces(input, options.limits);
    probe.reason = "six face files";
  } else if (kind.form == ProbeForm::Ktx2) {
    probe.cube = readKtx2(input, options.limits);
    probe.reason = "KTX2 cube map";
  }
  if (kind.form != ProbeForm::Image) {
    probe.kind = kind;
    for (Image& face : probe.cube.faces)
      prepareSource(face, LayoutGeometry{}, options.invalid, &probe.report, options.threads);
    return probe;
  }

  probe.image = readImage(input, options.limits);
  const Image& image = probe.image;
  if (options.kind) {
    probe.reason = "given";
  } else {
    const LayoutGuess guess = detectLayout(image);
    if (guess.layout) {
      kind.layout = *guess.layout;
      probe.reason = guess.reason;
    } else if (guess.ambiguous() && options.ball) {
      kind.layout = Layout::MirrorBall;
      probe.reason = "ball circle given";
    } else if (guess.ambiguous()) {
      throw Error(input, "square image, and its content does not decide between an angular map and a "
                         "mirror ball (" + guess.reason + ")", ErrorTopic::DiscLayout);
    } else {
      throw Error(input, sizeText(image.width, image.height) + " matches no probe layout (" + guess.reason + ")",
                  ErrorTopic::SourceLayout);
    }
  }
  probe.kind = kind;
  try {
    if (kind.layout == Layout::MirrorBall) {
      probe.geometry.layout = Layout::MirrorBall;
      probe.geometry.width = image.width;
      probe.geometry.height = image.height;
      if (options.ball) {
        checkBall(input, *options.ball, image.width, image.height);
        probe.geometry.disc = *options.ball;
      } else if (image.width == image.height) {
        probe.geometry.disc = {0.5 * image.width, 0.5 * image.height, 0.5 * image.width};
      } else {
        probe.geometry.disc = findMirrorBall(image, input);
        probe.reason += "; ball found by Hough transform";
      }
    } else {
      if (options.ball) throw Error("a ball circle is for mirror balls only", ErrorTopic::BallCircle);
      probe.geometry = LayoutGeometry::of(kind.layout, image.width, image.height);
    }
  } catch (const Error& e) {
    if (!e.file().empty()) throw;
    throw Error(input, e.problem());
  }
  if (kind.layout == Layout::LatLong) {
    const auto format = image.attributes.string("textureformat");
    probe.geometry.openexrLatLong = format && *format == "LatLong Environment";
  }
  prepareSource(probe.image, probe.geometry, options.invalid, &probe.report, options.threads);
  return probe;
}

ProbeKind outputKindFor(const std::string& output, const std::optional<ProbeKind>& requested) {
  const bool pattern = isFacePattern(output);
  const std::string ext = lowerExtension(output);
  ProbeKind kind;
  if (requested) {
    kind = *requested;
  } else if (pattern) {
    kind = {ProbeForm::Faces, Layout::Cube};
  } else if (ext == ".ktx2") {
    kind = {ProbeForm::Ktx2, Layout::Cube};
  } else {
    throw Error(output, "the extension does not say which layout to write (latlong, angular, mirrorball, "
                        "vcross, hcross, cube, hstrip, faces, ktx2)", ErrorTopic::TargetLayout);
  }
  if (kind.form == ProbeForm::Faces && !pattern)
    throw Error(output, "faces are written to a pattern holding {face}, e.g. sky_{face}.exr");
  if (kind.form != ProbeForm::Faces && pattern) throw Error(output, "{face} patterns are for face files", ErrorTopic::TargetLayout);
  if (kind.form == ProbeForm::Ktx2 && ext != ".ktx2") throw Error(output, "a KTX2 cube map is written as .ktx2");
  if (kind.form != ProbeForm::Ktx2 && ext == ".ktx2")
    throw Error(output, ".ktx2 holds cube maps only", ErrorTopic::TargetLayout);
  if (kind.form == ProbeForm::Image && kind.layout == Layout::Cube && ext != ".exr")
    throw Error(output, "cube (an OpenEXR envmap) is written as .exr");
  if (kind.form != ProbeForm::Ktx2) {
    const auto& known = imageOutputExtensions();
    const std::string faceExt = lowerExtension(pattern ? facePath(output, CubeFace::PosX) : fs::path(output));
    if (std::find(known.begin(), known.end(), faceExt) == known.end())
      throw Error(output, "unknown output format '" + faceExt + "'");
  }
  return kind;
}

SavedProbe saveProbe(const LoadedProbe& probe, const std::string& output, const ProbeSaveOptions& options) {
  SavedProbe saved;
  saved.kind = outputKindFor(output, options.kind);
  const Environment env = probe.environment();
  const bool cubeOut = saved.kind.form != ProbeForm::Image || isCubeLayout(saved.kind.layout);
  int face = probe.defaultFaceSize();
  std::array<int, 2> size{};
  if (options.size) {
    const int n = *options.size;
    if (n < 2 || n > 16384) throw Error(output, "the output size must be 2 .. 16384", ErrorTopic::OutputSize);
    if (cubeOut) {
      face = n;
    } else if (saved.kind.layout == Layout::LatLong) {
      if (n % 2) throw Error(output, "a lat-long's width must be even", ErrorTopic::OutputSize);
      size = {n, n / 2};
    } else {
      size = {n, n};
    }
  }
  if (cubeOut) {
    if (saved.kind.layout == Layout::Cube && saved.kind.form == ProbeForm::Image) face = std::max(face, 2);
    size = layoutSizeForFace(saved.kind.form == ProbeForm::Image ? saved.kind.layout : Layout::HStrip, face);
    saved.faceSize = face;
  } else if (!options.size) {
    size = layoutSizeForFace(saved.kind.layout, face);
  }
  WriteOptions write;
  write.exrPixelType = options.float32 ? PixelType::Float : PixelType::Half;
  write.exrCompression = options.exrCompression;
  write.keepAttributes = true;

  if (saved.kind.form == ProbeForm::Ktx2 && !options.mipmaps) {
    // Face by face through one reused buffer: no whole cube map in memory.
    FaceConverter converter(env, face, options.convert, &saved.report);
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
  if (saved.kind.form == ProbeForm::Ktx2 || saved.kind.form == ProbeForm::Faces) {
    const Cubemap cube = convertToCubemap(env, face, options.convert, &saved.report);
    saved.width = saved.height = face;
    if (saved.kind.form == ProbeForm::Ktx2) {
      Ktx2Options ktx;
      ktx.float32 = options.float32;
      ktx.mipmaps = options.mipmaps;
      ktx.threads = options.convert.threads;
      saved.clampedSamples = writeKtx2(output, cube, ktx).clampedSamples;
      saved.levels = options.mipmaps ? static_cast<int>(std::floor(std::log2(face))) + 1 : 1;
    } else {
      saved.clampedSamples = writeCubeFaces(output, cube, write).clampedSamples;
    }
    return saved;
  }
  if (options.mipmaps) throw Error(output, "mip levels are written to KTX2 only", ErrorTopic::Mipmaps);
  const LayoutGeometry target = LayoutGeometry::of(saved.kind.layout, size[0], size[1]);
  Image image = convertLayout(env, target, options.convert, &saved.report);
  image.attributes.set("probe:layout", std::string(layoutName(saved.kind.layout)));
  saved.width = image.width;
  saved.height = image.height;
  saved.clampedSamples = writeImage(output, image, write).clampedSamples;
  return saved;
}

}  // namespace probe
