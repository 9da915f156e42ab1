// PNG files read through libpng itself, described exactly as OpenImageIO 2.4 describes them
// (format, channel names, alpha, attribute names, values and order), so that nothing downstream
// can tell which library opened the file. image_io uses it for the PNGs photographs come in
// (8 or 16 bits, grey, grey + alpha, RGB, RGBA, not interlaced), so that a bracket of such PNGs
// never opens the OpenImageIO module (oiio_module.h) and never pays its 0.3 s of start-up; the
// rest (palette, 1, 2 and 4 bits, transparency chunks, interlacing, ICC profiles, Exif, XMP,
// chunks OpenImageIO would read that this does not) still goes through OpenImageIO.
//
// The parity is tested against OpenImageIO itself on every PNG the tests can reach and on files
// made to cover PNG's header variety (png_parity_test).
#pragma once

#include <filesystem>
#include <memory>

#include "oiio_module.h"

namespace probe::detail {

// The file opened and described through libpng, as an input with OpenImageIO's interface. Null
// when the file is not a PNG, is one that needs OpenImageIO's reader, or is one libpng cannot
// open (OpenImageIO then gives its own message). Rows can be read in order only, as UInt8 or
// UInt16 (the file's own type) or as Float (code / (2^bits - 1), as OpenImageIO converts).
std::unique_ptr<oiio::Input> openPng(const std::filesystem::path& path);

}  // namespace probe::detail
