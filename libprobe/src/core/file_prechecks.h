// Bounds checks on an image file's container structure, made before OpenImageIO or OpenEXR
// opens it. Their readers (Debian 12: OpenEXR 3.1.5, libpng 1.6.39, OpenImageIO 2.4.7) allocate
// or read at sizes the file claims before any header reaches probe's own checks (README,
// "Hostile files"). Nothing is decoded: each check walks only the structure it names, through a
// small read window (never the whole file):
//   OpenEXR  every header attribute's size against the bytes left in the file; the chunk offset
//            table against them too; the line or tile buffer OpenEXR sets up against the budget;
//   PNG      every chunk's length against the bytes left (and PNG's limit of 2^31 - 1);
//   JPEG     the APP13 Photoshop/IPTC block, the APP1 Exif and APP2 ICC headers against their
//            segments, and a NUL in every APP1, APP2 and APP13 segment (OpenImageIO strcmps them).
// Files without those signatures, and the problems the libraries report cleanly themselves, are
// left to the libraries.
#pragma once

#include <filesystem>

#include "probe/core/image_io.h"

namespace probe::detail {

// Throws probe::Error ("FILE: problem") when the file claims structure its bytes cannot hold.
void precheckImageFile(const std::filesystem::path& path, const ReadLimits& limits);

}  // namespace probe::detail
