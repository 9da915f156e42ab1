#include "preview/environment.h"

#include <algorithm>

#include "probe/core/error.h"
#include "probe/display/eye_adaptation.h"
#include "probe/display/tonemap.h"
#include "probe/layout/convert.h"

#include <cmath>
#include <glm/glm.hpp>

namespace probe::preview {

float meterEnvironment(const std::vector<Cubemap>& mips) {
  // A level of at most 64 texels a side: the average of logs is insensitive to the detail, and
  // the solid-angle mip chain keeps the energy of small bright sources.
  const Cubemap* level = &mips.front();
  for (const Cubemap& c : mips)
    if (c.size >= 1 && level->size > 64) level = &c;
  constexpr double kEpsilon = 1e-6;  // relative to the mean, below which a texel counts as black
  const int n = level->size;
  double sum = 0, weights = 0, mean = 0, meanWeights = 0;
  for (int pass = 0; pass < 2; ++pass)
    for (const Image& face : level->faces)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const double a = 2 * (x + 0.5) / n - 1, b = 2 * (y + 0.5) / n - 1;
          const double w = 1 / std::pow(1 + a * a + b * b, 1.5);
          const float* p = face.pixel(x, y);
          const double l = face.channels >= 3
                               ? display::luminance(glm::vec3(p[0], p[1], p[2]))
                               : p[0];
          const double v = std::isfinite(l) && l > 0 ? l : 0;
          if (pass == 0) {
            mean += w * v;
            meanWeights += w;
          } else {
            sum += w * std::log(kEpsilon * mean / meanWeights + v);
            weights += w;
          }
        }
  if (weights <= 0 || mean <= 0) return 0;
  return display::autoExposureStops(static_cast<float>(sum / weights), display::EyeAdaptationParams{});
}

PreparedEnvironment prepareEnvironment(const std::string& path, const EnvironmentOptions& options) {
  ProbeLoadOptions load;
  load.format = options.from;
  load.threads = options.threads;
  LoadedProbe probe = loadProbe(path, load);
  PreparedEnvironment out;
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
  out.meteredStops = meterEnvironment(out.mips);
  return out;
}

}  // namespace probe::preview
