// A probe file of any layout made ready for the renderer: its cube map at a face size the source
// can fill (capped), and the solid-angle mip chain. No GL here: the previewer runs this on a
// worker thread and uploads the result on the render thread.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "probe/layout/cubemap.h"
#include "probe/layout/probe_file.h"

namespace probe::preview {

struct EnvironmentOptions {
  std::optional<ProbeFormat> from;  // nothing: detected
  int faceSize = 0;                 // 0: the source's own resolution (probe::defaultFaceSize)
  int maxFaceSize = 2048;           // cap for the automatic size (GPU memory; 2048 = 200 MB RGBA16F)
  int threads = 0;
  std::optional<TransferSpec> transfer;  // integer files' codes; nothing: probe::defaultTransfer
  // A mirror ball's circle, camera and reflectance (probe::ProbeLoadOptions' rules).
  std::optional<Circle> ball;
  std::optional<double> ballDistance, ballReflectance;
};

struct PreparedEnvironment {
  std::string path;
  std::string description;  // probe::LoadedProbe::describe(): layout and size
  std::vector<Cubemap> mips;  // level 0 first
  // The exposure that maps the probe's log-average luminance over the sphere (each texel
  // weighted by its solid angle) to middle grey 0.18: what a light meter reading the whole
  // environment would set (probe::display::meterEnvironment).
  float meteredStops = 0;
  InputTransfer transfer;  // how the file's values were decoded
  std::string ballModel;   // a mirror ball's camera model and reflectance (LoadedProbe::ballModel)
  const Cubemap& cube() const { return mips.front(); }
};

// Throws probe::Error naming the file.
PreparedEnvironment prepareEnvironment(const std::string& path, const EnvironmentOptions& options = {});

}  // namespace probe::preview
