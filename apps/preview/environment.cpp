#include "preview/environment.h"

#include <algorithm>

#include "probe/core/error.h"
#include "probe/display/metering.h"
#include "probe/layout/convert.h"

namespace probe::preview {

PreparedEnvironment prepareEnvironment(const std::string& path, const EnvironmentOptions& options) {
  ProbeLoadOptions load;
  load.format = options.from;
  load.threads = options.threads;
  load.transfer = options.transfer;
  load.ball = options.ball;
  load.ballDistance = options.ballDistance;
  load.ballReflectance = options.ballReflectance;
  LoadedProbe probe = loadProbe(path, load);
  if (probe.ballModel.empty() && (options.ballDistance || options.ballReflectance))
    throw Error(path, "is a " + probe.describe() + "; --ball-distance and --ball-reflectance are for mirror balls");
  PreparedEnvironment out;
  out.transfer = probe.transfer;
  out.ballModel = probe.ballModel;
  out.path = path;
  out.description = probe.describe();
  const int natural = probe.defaultFaceSize();
  const int size = options.faceSize > 0 ? options.faceSize : std::min(natural, options.maxFaceSize);
  Cubemap cube;
  if (auto* faces = std::get_if<Cubemap>(&probe.source); faces && faces->size == size) {
    cube = std::move(*faces);
  } else {
    ConvertOptions convert;
    convert.threads = options.threads;
    cube = convertToCubemap(probe.environment(), size, convert);
  }
  out.mips = cubemapMipChain(cube, options.threads);
  out.meteredStops = display::meterEnvironment(out.mips);
  return out;
}

}  // namespace probe::preview
