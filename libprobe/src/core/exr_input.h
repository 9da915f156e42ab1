// OpenEXR files read through OpenEXR itself, with the header described exactly as OpenImageIO
// 2.4 describes it (channel order, alpha, attribute names), so that nothing downstream can tell
// which library opened the file. image_io uses it for every single-part EXR, so that a job on
// EXR files never opens the OpenImageIO module (oiio_module.h); the rest (multi-part,
// luminance/chroma and subsampled files) still goes through OpenImageIO.
//
// The parity is tested against OpenImageIO itself on every EXR the tests can reach
// (image_io_test, "ExrHeaderParity").
#pragma once

#include <ImfCompression.h>
#include <ImfInputFile.h>

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "oiio_module.h"

namespace probe::detail {

// OpenEXR's compressions by the names OpenImageIO gives them (the "compression" attribute), for
// the reader, the writer and the writer's option check alike.
struct ExrCompression {
  std::string_view name;
  Imf::Compression value;
};
inline constexpr std::array<ExrCompression, 10> kExrCompressions = {
    {{"none", Imf::NO_COMPRESSION},
     {"rle", Imf::RLE_COMPRESSION},
     {"zips", Imf::ZIPS_COMPRESSION},
     {"zip", Imf::ZIP_COMPRESSION},
     {"piz", Imf::PIZ_COMPRESSION},
     {"pxr24", Imf::PXR24_COMPRESSION},
     {"b44", Imf::B44_COMPRESSION},
     {"b44a", Imf::B44A_COMPRESSION},
     {"dwaa", Imf::DWAA_COMPRESSION},
     {"dwab", Imf::DWAB_COMPRESSION}}};

// OpenEXR's own thread pool sized on the first EXR read or write, to setProcessThreads' count
// (process_threads.cpp; one per hardware thread unless given).
void useOpenExrThreads();

// The file starts with OpenEXR's magic number.
bool hasExrSignature(const std::filesystem::path& path);

class ExrInput {
 public:
  ExrInput(ExrInput&&) noexcept;
  ExrInput& operator=(ExrInput&&) noexcept;
  ~ExrInput();

  // Opens and describes the file. Nothing when it needs OpenImageIO's general reader (multi-part,
  // luminance/chroma, subsampled channels). Throws probe::Error (naming the file) on a file
  // OpenEXR cannot open.
  static std::optional<ExrInput> open(const std::filesystem::path& path);

  // As OpenImageIO's ImageSpec would say (its attributes scalar only, in its order).
  const oiio::Spec& spec() const noexcept { return spec_; }

  // All pixels as float, channels in spec order, band by band into `pixels` (grown as rows
  // decode). Throws probe::Error on decoding errors.
  void readPixels(PixelBuffer& pixels);

 private:
  ExrInput() = default;
  std::filesystem::path path_;
  std::unique_ptr<Imf::InputFile> file_;
  oiio::Spec spec_;
};

}  // namespace probe::detail
