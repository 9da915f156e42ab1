// A probe file of any layout made ready for the renderer: its cube map at a face size the source
// can fill (capped), and the solid-angle mip chain. No GL here: the previewer runs this on a
// worker thread and uploads the result on the render thread.
#pragma once

#include <array>
#include <glm/vec3.hpp>
#include <optional>
#include <string>
#include <vector>

#include "probe/display/metering.h"
#include "probe/layout/cubemap.h"
#include "probe/layout/probe_file.h"

namespace probe::preview {

// What the pbr and chrome-grey materials are lit by (docs/ibl.md): the GGX-prefiltered chain
// (probe::prefilterGgx: level i roughness i / (N - 1)) from the probe at up to
// kLightingFaceSize-texel faces, and the irradiance's nine SH coefficients (probe::irradianceSh,
// E(n) = sum E_lm Y_lm(n)).
struct ImageBasedLighting {
  std::vector<Cubemap> specular;
  std::array<glm::vec3, 9> irradianceSh{};
  double milliseconds = 0;  // what making it cost
};

// The prefiltered chain's faces: level 0 at 128 texels, the last at 8 (as cmgen's
// --ibl-min-lod-size: a bilinear lookup of a 1- or 2-texel face is a poor stand-in for the smooth
// LD of a rough lobe), so 5 levels of roughness 0, 1/4, 1/2, 3/4, 1; level 1's 64-texel faces
// are finer than roughness 1/4 blurs. Polished surfaces read the probe itself.
inline constexpr int kLightingFaceSize = 128;
inline constexpr int kLightingMinFaceSize = 8;

// From the probe's solid-angle mip chain (level 0 the full cube): the first level at or under
// kLightingFaceSize, resampled to a power of two where it is not one; levels down to
// kLightingMinFaceSize (or 1 for smaller probes).
ImageBasedLighting makeLighting(const std::vector<Cubemap>& mips, int threads = 0);

// The 8-bit twin of the split screen's LDR side, as the renderer uploads it: each value times
// 2^stops, clamped to [0, 1] and rounded to 8 bits (the LDR side's scene values; the display pass
// divides by 2^stops again).
Cubemap ldrTwin(const Cubemap& cube, float stops);
// makeLighting of that twin, made from the first mip at or under 4 x kLightingFaceSize.
ImageBasedLighting makeLdrLighting(const std::vector<Cubemap>& mips, float stops, int threads = 0);

struct EnvironmentOptions {
  // How the file is read (its layout, limits, transfer, a mirror ball's circle, camera and
  // reflectance): probe::loadProbe's options.
  ProbeLoadOptions load;
  int faceSize = 0;        // 0: the source's own resolution (probe::defaultFaceSize)
  int maxFaceSize = 2048;  // cap for the automatic size (GPU memory; 2048 = 200 MB RGBA16F)
  bool lighting = false;   // make PreparedEnvironment::lighting (the pbr and chrome-grey materials)
  bool ldrLighting = false;  // and ldrLighting, from the 8-bit twin (their split screen)
};

struct PreparedEnvironment {
  std::string path;
  std::string description;    // probe::LoadedProbe::describe(): layout and size
  std::vector<Cubemap> mips;  // level 0 first
  // The exposure that maps the probe's log-average luminance over the sphere (each texel
  // weighted by its solid angle) to middle grey 0.18: what a light meter reading the whole
  // environment would set (probe::display::meterEnvironment).
  float meteredStops = 0;
  InputTransfer transfer;  // how the file's values were decoded
  std::string ballModel;   // a mirror ball's camera model and reflectance (LoadedProbe::ballModel)
  std::optional<ImageBasedLighting> lighting, ldrLighting;
  display::LuminanceHistogram histogram;  // of level 0, for the overlay's histogram
  const Cubemap& cube() const { return mips.front(); }
};

// Throws probe::Error naming the file. threads: of the whole preparation; 0 = one per hardware
// thread (probe/core/parallel.h).
PreparedEnvironment prepareEnvironment(const std::string& path,
                                       const EnvironmentOptions& options = {}, int threads = 0);

}  // namespace probe::preview
