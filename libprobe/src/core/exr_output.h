// OpenEXR files written through OpenEXR itself, with the header OpenImageIO 2.4's writer would
// make from the same spec (attribute names and types, compression and its level, envmap, the
// default capture date), so that an EXR job never opens the OpenImageIO module (oiio_module.h).
// The parity is tested against OpenImageIO's writer (image_io_test, "ExrWriterParity").
#pragma once

#include <filesystem>
#include <functional>

#include "oiio_module.h"

namespace probe::detail {

// Writes a scanline OpenEXR file: spec's size, channels (names), pixel type (Half or Float) and
// attributes (OpenImageIO's names; "compression" as probe's WriteOptions spell it). rows(y0, y1)
// returns rows [y0, y1) as samples of spec.pixelType (half bits or floats), channels
// interleaved, contiguous. threads: OpenEXR's compression, on its global pool (1: on the
// caller). Throws std::exception (OpenEXR's) on failure.
void writeExr(const std::filesystem::path& file, const oiio::Spec& spec,
              const std::function<const void*(int y0, int y1)>& rows, int threads = 0);

}  // namespace probe::detail
