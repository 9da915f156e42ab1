// Reading and writing image files. Every codec is OpenImageIO's (and through it OpenEXR's,
// libpng's, libjpeg's, libtiff's): nothing here decodes a byte of a file format itself.
//
// Shared rules:
//  - Every failure throws probe::Error naming the file and the problem in one line.
//  - Before any pixel memory is allocated, the header is checked against ReadLimits, so a file
//    that claims 10^6 x 10^6 pixels, or more bytes than the memory budget, is refused, not
//    attempted.
//  - Pixels are decoded in bands into a buffer that grows as data actually decodes: a tiny file
//    whose header claims a huge image fails at its first missing band with little memory
//    touched. (PNG is the exception OpenImageIO makes: it decodes the whole image at once, so a
//    PNG is refused when its file is too small to hold the pixels it claims at zlib's largest
//    compression ratio.) Known limits of the installed libraries: README, "Hostile files".
//  - Only the first subimage at its full resolution is read; deep and volume images are refused.
//  - Writes go to a temporary file beside the target, renamed over it only on success
//    (see AtomicFile): a failed or interrupted write never leaves a partial file behind and
//    never clobbers an existing good one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "probe/core/attributes.h"
#include "probe/core/exposure.h"
#include "probe/core/image.h"
#include "probe/core/transfer.h"

namespace probe {

enum class PixelType { UInt8, UInt16, UInt32, Half, Float, Double, Other };

// "uint8", "uint16", "uint32", "half", "float", "double", "other".
std::string_view pixelTypeName(PixelType type);

// Half the machine's physical memory, at least 1 GiB (what ReadLimits::maxBytes defaults to).
std::uint64_t defaultMemoryBudget();

struct ReadLimits {
  // Largest width x height a header may claim (default 2^28, e.g. 16384 x 16384).
  std::uint64_t maxPixels = std::uint64_t{1} << 28;
  // Largest channel count a header may claim.
  int maxChannels = 64;
  // Largest decoded pixel buffer, in bytes (width x height x channels x bytes per sample as
  // read: 4 for float, 2 for 16-bit codes).
  std::uint64_t maxBytes = defaultMemoryBudget();
};

struct ImageHeader {
  std::string format;  // OpenImageIO's name for it: "openexr", "hdr", "png", "jpeg", "tiff", ...
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<std::string> channelNames;
  // The alpha channel: OpenImageIO's (TIFF extra samples, PNG, EXR "A"), else a channel named
  // "A" or "Alpha"; -1 for none.
  int alphaChannel = -1;
  PixelType pixelType = PixelType::Other;
  int bitsPerSample = 0;  // significant bits of an integer format (12-bit TIFF says 12)
  int subimages = 1;
  Attributes attributes;
  ExposureInfo exposure;

  bool isHdr() const noexcept {
    return pixelType == PixelType::Half || pixelType == PixelType::Float ||
           pixelType == PixelType::Double;
  }
};

// Opens the file, reads and checks its header only.
ImageHeader readImageHeader(const std::filesystem::path& path, const ReadLimits& limits = {});

// Any format OpenImageIO reads, as float. Floating-point data comes through as stored; integer
// data is normalised to 0..1 (code / max code) with no colour or gamma conversion and no alpha
// premultiplication: it is *not* linearised (decodeInputTransfer in transfer.h does that).
Image readImage(const std::filesystem::path& path, const ReadLimits& limits = {});
// Same, also returning the header it checked.
Image readImage(const std::filesystem::path& path, ImageHeader& header,
                const ReadLimits& limits = {});

// An 8- or 16-bit integer file (PNG, JPEG, TIFF, PPM, ...) with its code values untouched.
// Floating-point files and deeper integer formats are refused with a clear Error.
// Compact: an 8-bit file's codes are kept as bytes (CodeImage::bytes, packed); Wide: always as
// 16-bit codes (CodeImage::codes).
enum class CodeStorage { Wide, Compact };
CodeImage readCodeImage(const std::filesystem::path& path, const ReadLimits& limits = {},
                        CodeStorage storage = CodeStorage::Wide);

struct WriteOptions {
  PixelType exrPixelType = PixelType::Half;  // Half or Float
  // OpenEXR compression: none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa, dwab
  // (dwaa/dwab take a level: "dwab:45").
  std::string exrCompression = "zip";
  int jpegQuality = 95;        // 1..100
  bool keepAttributes = true;  // write the image's Attributes into the file's header
  // 8-bit outputs (PNG, JPEG): colour channels (not alpha) encoded through this transfer to the
  // nearest code, so that a decoded code written back is the same code. Nothing: values 0..1
  // scaled by 255 as they are (display-referred data).
  std::optional<TransferSpec> ldrTransfer;
};

struct WriteReport {
  // Samples that the output type could not hold and were clamped: magnitudes above half's
  // 65504 in a half EXR, negatives in RGBE or 8/16-bit files, NaN/Inf (written as 0).
  std::uint64_t clampedSamples = 0;
};

// Output format from the extension: .exr (half or float), .hdr (Radiance RGBE; 1 channel is
// written as grey, a 4th channel is dropped), .png / .jpg / .jpeg (8-bit: encoded through
// WriteOptions::ldrTransfer, else values 0..1 scaled by 255), .tif / .tiff (32-bit float).
// threads: the conversion of the rows and OpenEXR's compression (probe/core/parallel.h).
WriteReport writeImage(const std::filesystem::path& path, const Image& image,
                       const WriteOptions& options = {}, int threads = 0);

// writeImage for an image made band by band as it is written (`probe assemble` merges each band
// of its output then: the whole float image is never held). `layout` gives the size, channels,
// channel names and attributes; its pixels are not read (leave them empty). rows(y0, y1) returns
// rows [y0, y1) with layout.channels floats per pixel, contiguous, valid until the next call; it
// is called top to bottom, a band at a time. What it throws propagates, and no output is left.
using RowSource = std::function<const float*(int y0, int y1)>;
WriteReport writeImageRows(const std::filesystem::path& path, const Image& layout,
                           const RowSource& rows, const WriteOptions& options = {},
                           int threads = 0);

// Code values to .png, .tif/.tiff (8 or 16 bit) or .jpg (8 bit), exactly.
void writeCodeImage(const std::filesystem::path& path, const CodeImage& image,
                    const WriteOptions& options = {});

// Extensions writeImage accepts, for messages and option validation.
const std::vector<std::string>& imageOutputExtensions();

}  // namespace probe
