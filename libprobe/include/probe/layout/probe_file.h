// Probe files of any layout: the one place that decides what a file (or face pattern) holds and
// how to write a converted probe, shared by `probe convert`, `probe info`, the benchmark and the
// previewer.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "probe/core/image_io.h"
#include "probe/layout/convert.h"
#include "probe/layout/cube_faces.h"
#include "probe/layout/detect.h"
#include "probe/layout/ktx2.h"

namespace probe {

// How a probe is kept: one image in a layout (the first seven, as Layout), six face files, or a
// KTX2 cube map.
enum class ProbeFormat { LatLong, Angular, MirrorBall, VCross, HCross, Cube, HStrip, Faces, Ktx2 };

// The layout of a one-image format; nothing for faces and KTX2.
std::optional<Layout> layoutOf(ProbeFormat format);
ProbeFormat formatOf(Layout layout);

// "latlong", ..., "hstrip" (and "vstrip" for cube), "faces", "ktx2" (for --from / --to); nothing
// when unknown.
std::optional<ProbeFormat> parseProbeFormat(std::string_view name);
std::string probeFormatName(ProbeFormat format);
// Every format's name, for messages: "latlong, angular, ..., faces or ktx2".
std::string probeFormatChoices();

// A path's extension, lowercased, with its dot (".exr"): what decides a file's kind.
std::string lowerExtension(const std::filesystem::path& path);

struct ProbeLoadOptions {
  std::optional<ProbeFormat> format;  // nothing: from the path ({face}, .ktx2) and detection
  std::optional<Circle> ball;         // mirror ball's circle in pixels; default inscribed or found
  ReadLimits limits;
  InvalidPixels invalid = InvalidPixels::Clamp;
  // How integer (8/16-bit) files' codes are decoded to linear light; nothing: defaultTransfer
  // (sRGB unless the file says otherwise). Float files are never decoded.
  std::optional<TransferSpec> transfer;
  // A mirror ball's camera and reflectance (LayoutGeometry::ballDistance, ballReflectance): the
  // values given here; else the file's own probe:ballDistance and probe:ballReflectance (a ball
  // probe wrote them); else the distance from the photo's EXIF focal length and the ball's size
  // (ball_camera.h), orthographic without, and kPolishedSteelReflectance.
  std::optional<double> ballDistance;     // ball diameters from the camera; 0: orthographic
  std::optional<double> ballReflectance;  // (0, 1]; 1: no correction
};

// A polished steel ball's reflectance at normal incidence (Schlick's rise to 1 at the rim on top).
inline constexpr double kPolishedSteelReflectance = 0.6;

// A probe read from one image: its pixels and where the environment lies in them.
struct LayoutImageProbe {
  Image image;
  LayoutGeometry geometry;
};

struct LoadedProbe {
  ProbeFormat format = ProbeFormat::LatLong;
  std::variant<LayoutImageProbe, Cubemap> source;  // a Cubemap for faces and KTX2
  std::string reason;                              // how the layout was decided
  ConvertReport report;                            // invalid pixels found and fixed while loading
  InputTransfer transfer;  // how the file's values were decoded (of the first face for faces)
  // A mirror ball's camera model and reflectance and where they came from: "perspective, camera
  // at 4.0 ball diameters (given: --ball-distance); reflectance 0.60 divided out (...)". Empty
  // for other layouts.
  std::string ballModel;

  Environment environment() const;
  int defaultFaceSize() const;
  std::string describe()
      const;  // "latlong 4096 x 2048", "faces 256", "mirrorball 900 x 900 (ball ...)"
};

// Reads, detects (or checks) the layout, and prepares the pixels for conversion. Throws
// probe::Error naming the file: unreadable files, a layout the image's shape cannot hold, a
// square image whose content does not decide between angular and mirrorball, a ball circle
// outside the image. threads: 0 = one per hardware thread (probe/core/parallel.h).
LoadedProbe loadProbe(const std::string& input, const ProbeLoadOptions& options = {},
                      int threads = 0);

// The ball options of a command that reads a probe and writes no mirror ball: throws probe::Error
// naming `input` when `options` give a camera distance or a reflectance and `probe` is no mirror
// ball ("is a latlong 64 x 32; --ball-distance and --ball-reflectance are for mirror balls").
// Not part of loadProbe: `probe convert --to mirrorball` gives the output ball's distance in the
// same options.
void checkBallOptions(const std::string& input, const LoadedProbe& probe,
                      const ProbeLoadOptions& options);

struct ProbeSaveOptions {
  std::optional<ProbeFormat> format;  // nothing: from the path (.ktx2, {face}); otherwise required
  std::optional<int>
      size;              // face edge (cube layouts, faces, KTX2), width (latlong), diameter (discs)
  bool float32 = false;  // 32-bit float output instead of half
  bool mipmaps = false;  // KTX2 only
  std::string exrCompression = "zip";
  double ballDistance =
      0;  // mirrorball output: the camera's distance in ball diameters; 0: orthographic
  ConvertOptions convert;
};

struct SavedProbe {
  ProbeFormat format = ProbeFormat::LatLong;
  int width = 0, height = 0;  // of the image, or the face size twice
  int faceSize = 0;           // for cube outputs
  int levels = 1;
  ConvertReport report;
  std::uint64_t clampedSamples = 0;         // beyond half's range, written as +-65504
  std::optional<TransferSpec> ldrTransfer;  // what 8-bit outputs were encoded with
};

// The output format a path asks for, or the reason it cannot be decided / is inconsistent.
// unsaid: the format to take when neither `requested` nor the path decides (a {face} pattern or
// .ktx2 still decide); nothing: that is an error.
ProbeFormat outputFormatFor(const std::string& output, const std::optional<ProbeFormat>& requested,
                            const std::optional<ProbeFormat>& unsaid = std::nullopt);

// Converts and writes (atomically; faces all or nothing). threads: the conversion's and the
// writer's; 0 = one per hardware thread (probe/core/parallel.h). The output does not depend on it.
SavedProbe saveProbe(const LoadedProbe& probe, const std::string& output,
                     const ProbeSaveOptions& options, int threads = 0);

}  // namespace probe
