#include "preview/environment.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>

#include "probe/core/error.h"
#include "probe/display/metering.h"
#include "probe/layout/convert.h"
#include "probe/lighting/prefilter.h"
#include "probe/lighting/sh.h"

namespace probe::preview {

namespace {

// The first level of a mip chain (level 0 first) at or under `size` texels, or the last level.
const Cubemap& firstMipAtMost(const std::vector<Cubemap>& mips, int size) {
  for (const Cubemap& m : mips)
    if (m.size <= size) return m;
  return mips.back();
}

}  // namespace

ImageBasedLighting makeLighting(const std::vector<Cubemap>& mips, int threads) {
  const auto start = std::chrono::steady_clock::now();
  if (mips.empty()) throw Error("no cube map to light with");
  const Cubemap* source = &firstMipAtMost(mips, kLightingFaceSize);
  Cubemap resampled;
  if (!std::has_single_bit(static_cast<unsigned>(source->size))) {
    resampled = convertToCubemap(
        Environment(*source), static_cast<int>(std::bit_floor(static_cast<unsigned>(source->size))),
        {}, nullptr, threads);
    source = &resampled;
  }
  ImageBasedLighting out;
  PrefilterOptions options;
  options.levels = 1;
  for (int size = source->size; size > kLightingMinFaceSize; size /= 2) ++options.levels;
  out.specular = prefilterGgx(*source, options, nullptr, threads);
  const SphericalHarmonics e = irradianceSh(projectSh(*source, 3, threads));
  for (int i = 0; i < 9; ++i)
    out.irradianceSh[static_cast<std::size_t>(i)] = glm::vec3(
        static_cast<float>(e.coefficients[i][0]), static_cast<float>(e.coefficients[i][1]),
        static_cast<float>(e.coefficients[i][2]));
  out.milliseconds =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

Cubemap ldrTwin(const Cubemap& cube, float stops) {
  Cubemap out = cube;
  const float scale = std::exp2(stops);
  for (Image& face : out.faces)
    for (float& v : face.pixels) {
      const float x = v * scale;
      const float clipped = x > 0.0f ? std::min(x, 1.0f) : 0.0f;  // NaN to 0, as the upload clamps
      v = std::round(clipped * 255.0f) / 255.0f;
    }
  return out;
}

ImageBasedLighting makeLdrLighting(const std::vector<Cubemap>& mips, float stops, int threads) {
  // The 8-bit photograph's clip and steps, taken at up to 4x the lighting's face size (finer
  // texels change the prefiltered levels by far less than the clip does) and filtered from there.
  if (mips.empty()) throw Error("no cube map to light with");
  return makeLighting(
      cubemapMipChain(ldrTwin(firstMipAtMost(mips, 4 * kLightingFaceSize), stops), threads),
      threads);
}

PreparedEnvironment prepareEnvironment(const std::string& path, const EnvironmentOptions& options,
                                       int threads) {
  LoadedProbe probe = loadProbe(path, options.load, threads);
  checkBallOptions(path, probe, options.load);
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
    cube = convertToCubemap(probe.environment(), size, {}, nullptr, threads);
  }
  out.mips = cubemapMipChain(cube, threads);
  out.meteredStops = display::meterEnvironment(out.mips);
  out.histogram = display::luminanceHistogram(out.cube());
  if (options.lighting) out.lighting = makeLighting(out.mips, threads);
  if (options.lighting && options.ldrLighting)
    out.ldrLighting = makeLdrLighting(out.mips, out.meteredStops, threads);
  return out;
}

}  // namespace probe::preview
