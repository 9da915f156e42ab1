// What a probe file is and holds, for reports such as `probe info`: its header, the layout it
// most likely is, and its range (luminance and invalid pixels for floating-point files, code
// values for 8/16-bit ones). A KTX2 cube map is described over its six faces.
#pragma once

#include <optional>
#include <string>

#include "probe/core/image_io.h"
#include "probe/core/stats.h"
#include "probe/layout/detect.h"
#include "probe/layout/ktx2.h"

namespace probe {

struct ProbeFileInfo {
  ImageHeader header;  // a KTX2 file's: one face, RGBA, half or float
  LayoutGuess layout;  // from the content of 8/16-bit files too, read as 0..1
  // Floating-point samples: `luminance`, `luminanceOver` and `invalid` are set. Otherwise the
  // file holds code values, and `codes` and `codeBits` are.
  bool hdr = false;
  LuminanceStats luminance;
  std::string luminanceOver;  // which pixels the statistics cover, in words
  InvalidPixelCounts invalid;
  CodeStats codes;
  int codeBits = 0;
  std::optional<Ktx2Header> ktx2;  // set for KTX2 cube maps
};

// Reads the whole file (within `limits`). Luminance statistics cover a cross's faces and a disc
// layout's disc only, so that the empty area does not count as black. Throws probe::Error naming
// the file.
ProbeFileInfo inspectFile(const std::string& file, const ReadLimits& limits = {});

}  // namespace probe
