#include "probe/layout/cube_faces.h"

#include <unistd.h>

#include <system_error>
#include <vector>

#include "probe/core/error.h"

namespace probe {
namespace fs = std::filesystem;

bool isFacePattern(const std::string& pattern) {
  return pattern.find("{face}") != std::string::npos;
}

fs::path facePath(const std::string& pattern, CubeFace face) {
  std::string out = pattern;
  for (auto at = out.find("{face}"); at != std::string::npos; at = out.find("{face}", at))
    out.replace(at, 6, std::string(cubeFaceName(face)));
  return out;
}

Cubemap readCubeFaces(const std::string& pattern, const ReadLimits& limits) {
  if (!isFacePattern(pattern))
    throw Error(pattern, "a faces pattern needs {face} (e.g. sky_{face}.exr)");
  Cubemap cube;
  fs::path first;
  for (CubeFace f : kCubeFaces) {
    const fs::path path = facePath(pattern, f);
    Image face = readImage(path, limits);
    if (face.width != face.height)
      throw Error(path, "face is " + std::to_string(face.width) + " x " +
                            std::to_string(face.height) + ", not square");
    if (f == CubeFace::PosX) {
      cube.size = face.width;
      cube.channels = face.channels;
      first = path;
    } else if (face.width != cube.size || face.channels != cube.channels) {
      throw Error(path, "face is " + std::to_string(face.width) + " x " +
                            std::to_string(face.height) + " with " + std::to_string(face.channels) +
                            " channels, but " + first.filename().string() + " is " +
                            std::to_string(cube.size) + " x " + std::to_string(cube.size) +
                            " with " + std::to_string(cube.channels));
    }
    cube.face(f) = std::move(face);
  }
  return cube;
}

WriteReport writeCubeFaces(const std::string& pattern, const Cubemap& cube,
                           const WriteOptions& options, int threads) {
  if (!isFacePattern(pattern))
    throw Error(pattern, "a faces pattern needs {face} (e.g. sky_{face}.exr)");
  const fs::path first = facePath(pattern, CubeFace::PosX);
  const fs::path dir = first.parent_path().empty() ? fs::path(".") : first.parent_path();
  static int counter = 0;
  const fs::path staging =
      dir / (".probe-faces-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::error_code ec;
  if (!fs::create_directory(staging, ec))
    throw Error(first,
                "cannot write here: " + (ec ? ec.message() : std::string("staging folder exists")));
  struct Cleanup {
    fs::path folder;
    ~Cleanup() {
      std::error_code e;
      fs::remove_all(folder, e);
    }
  } cleanup{staging};
  WriteReport report;
  for (CubeFace f : kCubeFaces) {
    const fs::path target = facePath(pattern, f);
    const fs::path staged =
        staging / (std::string(cubeFaceName(f)) + "-" + target.filename().string());
    try {
      report.clampedSamples += writeImage(staged, cube.face(f), options, threads).clampedSamples;
    } catch (const Error& e) {
      throw Error(target, e.problem());
    }
  }
  std::vector<fs::path>
      placed;  // all or nothing: a face that cannot be placed takes these back out
  for (CubeFace f : kCubeFaces) {
    const fs::path target = facePath(pattern, f);
    fs::rename(staging / (std::string(cubeFaceName(f)) + "-" + target.filename().string()), target,
               ec);
    if (ec) {
      std::error_code ignored;
      for (const fs::path& p : placed) fs::remove(p, ignored);
      throw Error(target, "cannot rename into place: " + ec.message());
    }
    placed.push_back(target);
  }
  return report;
}

}  // namespace probe
