// Probe files of any layout: the one place that decides what a file (or face pattern) holds and
// how to write a converted probe, shared by `probe convert`, `probe info`, the benchmark and the
// previewer.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "probe/core/image_io.h"
#include "probe/layout/convert.h"
#include "probe/layout/cube_faces.h"
#include "probe/layout/ktx2.h"
#include "probe/layout/detect.h"

namespace probe {

// Where a probe is kept: one image in a layout, six face files, or a KTX2 cube map.
enum class ProbeForm { Image, Faces, Ktx2 };

struct ProbeKind {
  ProbeForm form = ProbeForm::Image;
  Layout layout = Layout::LatLong;  // for ProbeForm::Image
};

// "latlong", ..., "faces", "ktx2" (for --from / --to); nothing when unknown.
std::optional<ProbeKind> parseProbeKind(const std::string& name);
std::string probeKindName(const ProbeKind& kind);

struct ProbeLoadOptions {
  std::optional<ProbeKind> kind;  // nothing: from the path ({face}, .ktx2) and detection
  std::optional<Circle> ball;     // mirror ball's circle in pixels; default inscribed or found
  ReadLimits limits;
  InvalidPixels invalid = InvalidPixels::Clamp;
  int threads = 0;
};

struct LoadedProbe {
  ProbeKind kind;
  Image image;           // ProbeForm::Image
  Cubemap cube;          // faces / KTX2
  LayoutGeometry geometry;
  std::string reason;    // how the layout was decided
  ConvertReport report;  // invalid pixels found and fixed while loading

  Environment environment() const;
  int defaultFaceSize() const;
  std::string describe() const;  // "latlong 4096 x 2048", "faces 256", "mirrorball 900 x 900 (ball ...)"
};

// Reads, detects (or checks) the layout, and prepares the pixels for conversion. Throws
// probe::Error naming the file: unreadable files, a layout the image's shape cannot hold, a
// square image whose content does not decide between angular and mirrorball, a ball circle
// outside the image.
LoadedProbe loadProbe(const std::string& input, const ProbeLoadOptions& options = {});

struct ProbeSaveOptions {
  std::optional<ProbeKind> kind;  // nothing: from the path (.ktx2, {face}); otherwise required
  std::optional<int> size;        // face edge (cube layouts, faces, KTX2), width (latlong), diameter (discs)
  bool float32 = false;           // 32-bit float output instead of half
  bool mipmaps = false;           // KTX2 only
  std::string exrCompression = "zip";
  ConvertOptions convert;
};

struct SavedProbe {
  ProbeKind kind;
  int width = 0, height = 0;  // of the image, or the face size twice
  int faceSize = 0;           // for cube outputs
  int levels = 1;
  ConvertReport report;
  std::uint64_t clampedSamples = 0;  // beyond half's range, written as +-65504
};

// The output kind a path asks for, or the reason it cannot be decided / is inconsistent.
ProbeKind outputKindFor(const std::string& output, const std::optional<ProbeKind>& requested);

// Converts and writes (atomically; faces all or nothing).
SavedProbe saveProbe(const LoadedProbe& probe, const std::string& output, const ProbeSaveOptions& options);

}  // namespace probe
