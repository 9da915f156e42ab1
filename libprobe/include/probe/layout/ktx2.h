// KTX2 cube map files (Khronos KTX 2.0), for engines and the previewer.
//
// Uncompressed VK_FORMAT_R16G16B16A16_SFLOAT (97) or VK_FORMAT_R32G32B32A32_SFLOAT (109),
// faceCount 6, layerCount 0, pixelDepth 0, no supercompression. Faces in Vulkan / OpenGL order
// (+X -X +Y -Y +Z -Z) and orientation (see directions.h), rows top first (KTXorientation "rd"),
// alpha 1. An optional mip chain down to 1 x 1, each level filtered over solid angle from the one
// above; level data stored smallest level first, each level 8-byte aligned (16 for 32-bit
// floats), as the specification requires. The data format descriptor is the basic block (RGBSDA,
// BT.709 primaries, linear transfer, straight alpha). No Debian package writes KTX2, so this is
// written here from the specification; a test reads the files back with an independent parser.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "probe/core/image_io.h"
#include "probe/layout/cubemap.h"

namespace probe {

struct Ktx2Options {
  bool float32 = false;  // RGBA32F instead of RGBA16F
  bool mipmaps = false;
  // Further key/value data (besides KTXorientation and KTXwriter), written sorted by key as the
  // specification requires; values are written as UTF-8 strings with their terminating NUL.
  std::vector<std::pair<std::string, std::string>> keyValues;
};

// Writes atomically (temporary then rename). The report counts samples beyond half's range
// (clamped to +-65504) and non-finite ones (written as 0). threads: the mip chain's, with
// options.mipmaps (probe/core/parallel.h); the file does not depend on it.
WriteReport writeKtx2(const std::filesystem::path& path, const Cubemap& cube,
                      const Ktx2Options& options = {}, int threads = 0);

// Writes a given mip chain (level 0 first, each level half the size of the one before, rounded
// down, at least 1), atomically; options.mipmaps is ignored.
WriteReport writeKtx2Levels(const std::filesystem::path& path, const std::vector<Cubemap>& levels,
                            const Ktx2Options& options = {});

// Writes a single-level KTX2 cube map face by face (+X -X +Y -Y +Z -Z), so no whole cube map
// needs to be held: open, six writeFace() calls, commit(). Nothing appears at `path` unless
// commit() succeeds. Mip chains need the whole cube: use writeKtx2.
class Ktx2Writer {
 public:
  Ktx2Writer(const std::filesystem::path& path, int faceSize, bool float32 = false);
  ~Ktx2Writer();
  Ktx2Writer(const Ktx2Writer&) = delete;
  Ktx2Writer& operator=(const Ktx2Writer&) = delete;
  void writeFace(const Image& face);  // faceSize x faceSize, 1..4 channels
  WriteReport commit();

  struct State;  // implementation detail

 private:
  std::unique_ptr<State> state_;
};

struct Ktx2Header {
  int faceSize = 0;    // a table's width
  int height = 0;      // a table's height (a cube map's: faceSize)
  bool table = false;  // an RG16F / RG32F 2-D table (writeKtx2Table), not a cube map
  int levels = 1;
  bool float32 = false;  // RGBA32F (RG32F), else RGBA16F (RG16F)
  std::vector<std::pair<std::string, std::string>>
      keyValues;  // as stored (string values, NUL dropped)
};

// A 2-D table of two channels (the first two of `table`), as VK_FORMAT_R16G16_SFLOAT (83) or, with
// options.float32, R32G32_SFLOAT (103): one face, one level, rows top first, the same key/value
// rules; for the DFG table (probe dfg). Atomic; options.mipmaps is ignored.
WriteReport writeKtx2Table(const std::filesystem::path& path, const Image& table,
                           const Ktx2Options& options = {});
// Reads such a table back (2 channels, R and G); a cube map is refused with one line.

// The first level of an uncompressed RGBA16F / RGBA32F KTX2 cube map, as a 4-channel Cubemap.
// Anything else (other formats, arrays, supercompression, truncated or inconsistent files, and
// RG tables: readKtx2Table) is refused with one line naming the file.
// `header`, when given, receives what readKtx2Header would return (the file is read once).
Cubemap readKtx2(const std::filesystem::path& path, const ReadLimits& limits = {},
                 Ktx2Header* header = nullptr);

// The header of a file readKtx2 or readKtx2Table accepts (the same checks, no pixel data read).
Ktx2Header readKtx2Header(const std::filesystem::path& path, const ReadLimits& limits = {});

Image readKtx2Table(const std::filesystem::path& path, const ReadLimits& limits = {},
                    Ktx2Header* header = nullptr);

// True when the file starts with the KTX2 identifier.
bool isKtx2File(const std::filesystem::path& path);

}  // namespace probe
