// `probe preview`: the probes lighting a mirror, glass or coloured object in a window.
#include <filesystem>

#include "commands.h"
#include "preview/mesh.h"
#include "preview/viewer.h"
#include "probe/core/error.h"
#include "view_options.h"

namespace probe::cli {
namespace {

struct PreviewCliOptions {
  std::vector<std::string> probes;
  std::string size = "1280x720";
  ViewOptions view;
  std::string script;
  int frames = 0;
  std::string stateFile;
  std::string screenshotDir = ".";
  bool hidden = false;
  bool watch = false;
};

int runPreview(const PreviewCliOptions& o) {
  preview::ViewerOptions v;
  bool wantsOcio = false;
  preview::OcioView ocio;
  v.settings = o.view.settings(wantsOcio, ocio);
  if (wantsOcio) v.ocio = ocio;
  v.environment = o.view.environment();
  // Refuse missing files before a window opens; corrupt ones are found by the loader.
  for (const std::string& p : o.probes) {
    if (p.find("{face}") == std::string::npos && !std::filesystem::exists(p))
      throw Error(std::filesystem::path(p), "no such file");
    v.probes.push_back(p);
  }
  const std::vector<std::string>& builtin = preview::builtinMeshNames();
  const bool isBuiltin = std::find(builtin.begin(), builtin.end(), o.view.mesh) != builtin.end();
  if (!isBuiltin && !std::filesystem::exists(o.view.mesh))
    throw Error(std::filesystem::path(o.view.mesh), "no such mesh file (or use sphere, torus)");
  v.meshes.push_back(o.view.mesh);
  for (const std::string& b : builtin)
    if (b != o.view.mesh) v.meshes.push_back(b);
  const auto [width, height] = parseSize(o.size);
  v.width = width;
  v.height = height;
  v.meter = !o.view.rawExposure;
  v.script = o.script;
  v.frames = o.frames;
  v.stateFile = o.stateFile;
  v.screenshotDir = o.screenshotDir;
  v.hidden = o.hidden;
  v.watch = o.watch;
  return preview::runViewer(v);
}

}  // namespace

Command addPreviewCommand(CLI::App& app) {
  auto o = std::make_shared<PreviewCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "preview",
      "Look at probes lighting a reflective or refractive object in a window (F1 lists the keys; "
      "C cycles through the probes given, M through the meshes)");
  cmd->add_option("probes", o->probes, "probe files, any layout probe convert reads")->required();
  cmd->add_option("--size", o->size, "window size WIDTHxHEIGHT")->capture_default_str();
  o->view.add(*cmd);
  cmd->add_option("--script", o->script,
                  "synthetic input, one item per frame once loaded: \"E, Ctrl+E, H, Right, "
                  "drag:left:40:0, scroll:1\"");
  cmd->add_option("--frames", o->frames,
                  "quit this many frames after the script (0: when the window closes)");
  cmd->add_option("--state-file", o->stateFile, "write the final values as JSON to this file");
  cmd->add_option("--screenshot-dir", o->screenshotDir, "where F12 writes its PNG and EXR")
      ->capture_default_str();
  cmd->add_flag("--hidden", o->hidden, "do not show the window (tests)");
  cmd->add_flag("--watch", o->watch,
                "reload the probe on screen when its file changes (W toggles it)");
  return [o] { return runPreview(*o); };
}

}  // namespace probe::cli
