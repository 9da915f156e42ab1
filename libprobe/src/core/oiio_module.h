// The OpenImageIO side of image_io, built as a shared module of its own (probe_oiio) and opened
// the first time a file needs it.
//
// Why a module: Debian 12's libOpenImageIO pulls in 261 shared libraries (ffmpeg, GStreamer,
// GDAL, DCMTK, ...), and binding their symbols costs 0.26 s in every process that links it,
// before main runs (docs/benchmarks.md, "Start-up"). OpenEXR files, the toolkit's own format,
// are read through OpenEXR directly (exr_input.h); a job that reads and writes only EXR and KTX2
// never opens this module and never pays that.
//
// The interface is plain C++ over standard types and probe's header-only value types, so that
// the module holds no copy of libprobe (no second thread pool, no second set of statics). It
// never throws across the boundary: failures come back as false or null with a message.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "probe/core/attributes.h"
#include "probe/core/image_io.h"

namespace probe::detail::oiio {

// Bumped whenever anything below changes: a module from another build is refused.
inline constexpr int kInterfaceVersion = 1;

// What OpenImageIO's ImageSpec says, as far as image_io uses it.
struct Spec {
  std::string format;  // OpenImageIO's format name: "png", "jpeg", "tiff", "openexr", ...
  int x = 0, y = 0, z = 0;
  int width = 0, height = 0, depth = 1, channels = 0;
  std::vector<std::string> channelNames;
  int alphaChannel = -1;
  PixelType pixelType = PixelType::Other;  // the widest of the channels' formats
  int bitsPerSample = 0;                   // oiio:BitsPerSample, else the format's size
  int subimages = 1;
  int tileWidth = 0, tileHeight = 0;
  bool deep = false;
  // Scalar attributes only (int, float, string), in the spec's order. On output: what the
  // file's header is given (OpenImageIO's names, "compression" included).
  std::vector<Attribute> attributes;
};

class Input {
 public:
  virtual ~Input() = default;
  virtual const Spec& spec() const = 0;
  // Rows [y0, y1) of the data window, all channels, as `type` (UInt8, UInt16 or Float),
  // contiguous into `out`. False on any decoding error (see error()).
  virtual bool readRows(int y0, int y1, PixelType type, void* out) = 0;
  // This input's error, else OpenImageIO's global one, as it was reported (both are always
  // fetched, so that OpenImageIO prints no unretrieved errors at exit).
  virtual std::string error() = 0;
};

class Output {
 public:
  virtual ~Output() = default;
  // Opens `file` for an image of spec's size, channels, names, alpha, pixelType (UInt8, UInt16,
  // Half or Float) and attributes.
  virtual bool open(const std::string& file, const Spec& spec) = 0;
  // Rows [y0, y1) of samples of `type`, contiguous.
  virtual bool writeRows(int y0, int y1, PixelType type, const void* data) = 0;
  virtual bool close() = 0;
  virtual std::string error() = 0;
};

struct Module {
  int interfaceVersion;
  // Opens a file for reading (stored values, no alpha premultiplication). Null on failure, with
  // OpenImageIO's message in `error`.
  std::unique_ptr<Input> (*open)(const std::string& path, std::string& error);
  // An output for the format of the path's extension. Null on failure, with the message.
  std::unique_ptr<Output> (*create)(const std::string& path, std::string& error);
  // OpenImageIO's own header limits (limits:imagesize_MB, limits:channels).
  void (*setLimits)(int imageSizeMB, int channels);
};

// The module, opened on the first call (thread-safe). Throws probe::Error naming the module's
// file when it cannot be opened or is from another build. Where it is looked for, in order:
// $PROBE_OIIO_MODULE; beside the running executable; where this build put it.
const Module& module();

// Whether this process has opened the module (for tests and the start-up benchmark).
bool moduleLoaded();

}  // namespace probe::detail::oiio

// The module's one exported symbol.
extern "C" const probe::detail::oiio::Module* probe_oiio_module();
