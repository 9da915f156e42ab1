// `probe render`: the previewer's renderer with no display (EGL device or Mesa surfaceless), one
// frame written to a file: PNG/JPEG tone-mapped for display, EXR the linear HDR framebuffer.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "preview/environment.h"
#include "preview/gl/headless_context.h"
#include "preview/mesh.h"
#include "preview/renderer.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/layout/probe_file.h"
#include "quiet_stderr.h"
#include "view_options.h"

namespace probe::cli {
namespace {

struct RenderCliOptions {
  std::string input;
  std::string output;
  std::string size = "1280x720";
  ViewOptions view;
  bool quiet = false;
};

int runRender(const RenderCliOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const std::filesystem::path out = o.output;
  const std::string ext = lowerExtension(out);
  const bool linear = ext == ".exr";
  if (!linear && ext != ".png" && ext != ".jpg" && ext != ".jpeg" && ext != ".tif" &&
      ext != ".tiff")
    throw Error(out, "use .png, .jpg or .tif (tone-mapped) or .exr (linear HDR)");
  const auto [width, height] = parseSize(o.size);
  bool wantsOcio = false;
  preview::OcioView ocio;
  preview::RenderSettings settings = o.view.settings(wantsOcio, ocio);

  // Read everything before creating a context, so that bad input fails fast and alone.
  preview::PreparedEnvironment environment = [&] {
    QuietStderr silence;
    preview::EnvironmentOptions options = o.view.environment();
    // The pbr materials' lighting, and the LDR side's own when the screen is split.
    options.lighting = display::usesImageBasedLighting(settings.material);
    options.ldrLighting = options.lighting && settings.split;
    return preview::prepareEnvironment(o.input, options);
  }();
  preview::MeshData mesh = preview::meshByName(o.view.mesh);

  preview::gl::HeadlessContext context;
  preview::Renderer renderer;
  // Display outputs are metered (the probe's log-average to middle grey) unless asked not to;
  // the EXR is the scene-linear buffer, scaled by --exposure alone.
  settings.baseExposureStops = (linear || o.view.rawExposure) ? 0.0f : environment.meteredStops;
  renderer.setEnvironment(environment.cube(), environment.mips, environment.meteredStops);
  if (environment.lighting)
    renderer.setLighting(*environment.lighting,
                         environment.ldrLighting ? &*environment.ldrLighting : nullptr);
  renderer.setMesh(mesh);
  if (wantsOcio) renderer.setOcioView(ocio);
  const Image image = renderer.renderToImage(
      settings, width, height, linear ? preview::OutputKind::Linear : preview::OutputKind::Display);
  WriteOptions write;
  writeImage(out, image, write);
  if (o.quiet) return 0;
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  std::printf(
      "%s: %d x %d, %s %s, %s, exposure %+.2f stops, %d bloom levels; probe %s, "
      "cube faces %d; %s in %.0f ms\n",
      o.output.c_str(), width, height, display::materialName(settings.material).data(),
      mesh.name.c_str(),
      settings.useOcio ? ("OCIO " + renderer.ocioDescription()).c_str()
                       : (linear ? "linear HDR" : display::toneMapName(settings.toneMap).data()),
      renderer.lastExposureStops(), renderer.bloomLevels(), environment.description.c_str(),
      environment.cube().size, preview::gl::describeCurrentContext().c_str(), ms);
  if (environment.transfer.decoded || environment.transfer.requested)
    std::printf("  input      %s\n", environment.transfer.describe().c_str());
  if (!environment.ballModel.empty())
    std::printf("  mirror ball: %s\n", environment.ballModel.c_str());
  if (environment.lighting) {
    const display::MaterialParams& m = settings.materialParams;
    if (settings.material == display::Material::Pbr)
      std::printf(
          "  pbr        base colour %.3g,%.3g,%.3g, roughness %.3g, metallic %.3g, reflectance "
          "%.3g\n",
          m.color.r, m.color.g, m.color.b, m.roughness, m.metallic, m.reflectance);
    std::printf(
        "  lighting   GGX chain of %zu levels from %d-texel faces, SH irradiance, DFG table; made "
        "in %.0f ms%s\n",
        environment.lighting->specular.size(), environment.lighting->specular.front().size,
        environment.lighting->milliseconds,
        environment.ldrLighting ? " (and again for the LDR side)" : "");
  }
  return 0;
}

}  // namespace

Command addRenderCommand(CLI::App& app) {
  auto o = std::make_shared<RenderCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render",
      "Render the preview headless (no display needed) to an image file: .png/.jpg "
      "tone-mapped, .exr the linear HDR framebuffer (exposure and bloom applied, no curve)");
  cmd->add_option("probe", o->input, "the probe, any layout probe convert reads")->required();
  cmd->add_option("-o,--output", o->output, "output image: .png, .jpg, .tif or .exr")->required();
  cmd->add_option("--size", o->size, "WIDTHxHEIGHT")->capture_default_str();
  o->view.add(*cmd);
  cmd->add_flag("-q,--quiet", o->quiet, "print nothing on success");
  return [o] { return runRender(*o); };
}

}  // namespace probe::cli
