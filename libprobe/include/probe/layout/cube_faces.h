// Cube maps as six face files named by a pattern ("sky_{face}.exr"), each face an ordinary
// image in any format the image I/O reads and writes, in OpenGL face order and orientation.
#pragma once

#include <filesystem>
#include <string>

#include "probe/core/image_io.h"
#include "probe/layout/cubemap.h"

namespace probe {

// Six face files from a pattern holding "{face}" (px nx py ny pz nz): "sky_{face}.exr".
bool isFacePattern(const std::string& pattern);
std::filesystem::path facePath(const std::string& pattern, CubeFace face);

// Reads the six faces; every face must exist, be square, and match the others in size and
// channel count (the error names the file that does not).
Cubemap readCubeFaces(const std::string& pattern, const ReadLimits& limits = {});

// Writes the six faces all or nothing: into a hidden folder beside them, then renamed into place.
WriteReport writeCubeFaces(const std::string& pattern, const Cubemap& cube,
                           const WriteOptions& options = {}, int threads = 0);

}  // namespace probe
