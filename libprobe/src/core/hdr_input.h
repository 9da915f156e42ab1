// Radiance RGBE (.hdr) files decoded by stb_image (Debian's libstb, which every probe process
// loads already), described exactly as OpenImageIO 2.4 describes them, so that reading a .hdr
// lat-long never opens the OpenImageIO module (oiio_module.h) and never pays its 0.3 s of
// start-up: a third of a 4K conversion's whole process.
//
// Only the plain files go this way: magic "#?RADIANCE" or "#?RGBE", header lines that are
// comments, FORMAT=32-bit_rle_rgbe (which must be there, as OpenImageIO requires) or one
// EXPOSURE=, and the standard orientation "-Y H +X W".
// The rest (XYZE data, GAMMA, PRIMARIES, PIXASPECT, COLORCORR, VIEW, other orientations, several
// EXPOSURE lines) still goes through OpenImageIO, as does a file whose size stb_image refuses.
//
// The parity is tested against OpenImageIO on every .hdr the tests can reach and on files made to
// cover the header's variety and both pixel encodings (hdr_parity_test).
#pragma once

#include <filesystem>
#include <memory>

#include "oiio_module.h"

namespace probe::detail {

// The file opened and described, as an input with OpenImageIO's interface; null when it is not a
// plain .hdr (above). The pixels are decoded on the first readRows, after the caller has checked
// the header against its limits; rows are read in order, as Float only. Data that ends early is
// an error (stb_image alone would read zeros past the end).
std::unique_ptr<oiio::Input> openHdr(const std::filesystem::path& path);

}  // namespace probe::detail
