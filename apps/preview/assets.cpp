#include "preview/assets.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

namespace probe::preview {

Assets::Assets(const ViewerOptions& options, Controls& controls)
    : o_(options), controls_(controls), probeNames_(options.probes), meshNames_(options.meshes) {}

Assets::Stamp Assets::stampOf(const std::string& file) {
  std::error_code ec, ec2;
  Stamp s;
  s.time = std::filesystem::last_write_time(file, ec);
  s.size = std::filesystem::file_size(file, ec2);
  s.valid = !ec && !ec2;
  return s;
}

std::future<PreparedEnvironment> Assets::loadProbeFile(const std::string& file) {
  return loader_.submit([file, env = o_.environment, threads = o_.threads] {
    return prepareEnvironment(file, env, threads);
  });
}

void Assets::startLoading() {
  probes_.resize(o_.probes.size());
  lighting_.resize(o_.probes.size());
  reloads_.resize(o_.probes.size());
  for (const std::string& p : o_.probes) stamps_.push_back(stampOf(p));
  meshes_.resize(o_.meshes.size());
  for (std::size_t i = 0; i < std::max(o_.probes.size(), o_.meshes.size()); ++i) {
    if (i < o_.probes.size()) probes_[i].future = loadProbeFile(o_.probes[i]);
    if (i < o_.meshes.size())
      meshes_[i].future = loader_.submit([name = o_.meshes[i]] { return meshByName(name); });
  }
}

bool Assets::poll() {
  pollLoading();
  watchProbes();
  return !nothingToShow_;
}

// A file that fails to load is one line on stderr and a non-zero exit code. The window closes
// only when there is nothing to show (the first probe or mesh failed before anything was on
// screen); a later one is reported in the overlay while the window keeps rendering what it has.
void Assets::pollLoading() {
  for (std::size_t i = 0; i < probes_.size(); ++i)
    if (probes_[i].poll() && probes_[i].failed)
      fail(probes_[i].error, uploadedProbe_ < 0 && i == 0);
  for (std::size_t i = 0; i < meshes_.size(); ++i)
    if (meshes_[i].poll() && meshes_[i].failed) fail(meshes_[i].error, uploadedMesh_ < 0 && i == 0);
}

void Assets::fail(const std::string& message, bool nothingToShow) {
  std::fprintf(stderr, "probe: %s\n", message.c_str());
  exitCode_ = 1;
  if (nothingToShow) nothingToShow_ = true;
}

// --watch / W: four times a second, the probe on screen is reloaded when its file's time or
// size changed since its load started. The new one replaces it once loaded (and once no
// lighting is being made from the old); one that fails to load is one line on stderr and in
// the overlay, and the last good one stays (a tool may be halfway through writing the file:
// the next change is tried again).
void Assets::watchProbes() {
  ViewerState& st = controls_.state();
  const auto i = static_cast<std::size_t>(st.probeIndex);
  Loading<PreparedEnvironment>& r = reloads_[i];
  if (r.pending() && !lighting_[i].pending() && r.poll()) {
    if (r.failed) {
      reloadError_ = r.error;
      std::fprintf(stderr, "probe: %s (reloading; still showing the last good one)\n",
                   r.error.c_str());
    } else {
      probes_[i].value = std::move(r.value);
      probes_[i].failed = false;
      lighting_[i] = {};
      if (uploadedProbe_ == st.probeIndex) uploadedProbe_ = -1;
      if (uploadedLighting_ == st.probeIndex) uploadedLighting_ = -1;
      reloadError_.clear();
      ++st.reloads;
      std::printf("reloaded: %s\n", probeNames_[i].c_str());
    }
    r = {};
  }
  if (!st.watch || r.pending()) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - lastWatch_ < std::chrono::milliseconds(250)) return;
  lastWatch_ = now;
  const Stamp current = stampOf(probeNames_[i]);
  if (!current.valid || current == stamps_[i]) return;
  stamps_[i] = current;
  r.future = loadProbeFile(probeNames_[i]);
}

// Each file loads on the loader, in the order dropped, and is shown as soon as it is ready; one
// that fails is reported as a failed probe or mesh is. Meshes are Assimp's formats.
void Assets::drop(const std::vector<std::string>& files) {
  static const std::vector<std::string> kImages = {".exr", ".hdr",  ".pic", ".png", ".jpg", ".jpeg",
                                                   ".tif", ".tiff", ".ppm", ".pfm", ".ktx2"};
  for (const std::string& file : files) {
    std::string ext = std::filesystem::path(file).extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const bool image = std::find(kImages.begin(), kImages.end(), ext) != kImages.end();
    if (image) {
      probes_.emplace_back();
      stamps_.push_back(stampOf(file));
      probes_.back().future = loadProbeFile(file);
      lighting_.emplace_back();
      reloads_.emplace_back();
      probeNames_.push_back(file);
      controls_.addProbe();
    } else {
      meshes_.emplace_back();
      meshes_.back().future = loader_.submit([file] { return meshByName(file); });
      meshNames_.push_back(file);
      controls_.addMesh();
    }
    std::printf("dropped: %s (%s)\n", file.c_str(), image ? "probe" : "mesh");
  }
}

// Starts making probe i's lighting if nothing has yet.
void Assets::requestLighting(std::size_t i) {
  Loading<LightingPair>& l = lighting_[i];
  if (l.pending() || l.value || l.failed || !probes_[i].value) return;
  const PreparedEnvironment* env = &*probes_[i].value;
  const int threads = o_.threads;
  l.future = loader_.submit([env, threads] {
    LightingPair pair;
    pair.hdr = makeLighting(env->mips, threads);
    pair.ldr = makeLdrLighting(env->mips, env->meteredStops, threads);
    return pair;
  });
}

Assets::Shown Assets::show(Renderer& renderer) {
  ViewerState& st = controls_.state();
  const auto& probe = probes_[index(st.probeIndex)];
  if (probe.value && uploadedProbe_ != st.probeIndex) {
    renderer.setEnvironment(probe.value->cube(), probe.value->mips, probe.value->meteredStops);
    uploadedProbe_ = st.probeIndex;
  }
  // Metered by the probe on screen (the last good one while the selected one failed).
  const auto* onScreen = uploadedProbe_ >= 0 ? &probes_[index(uploadedProbe_)] : nullptr;
  st.settings.baseExposureStops =
      (o_.meter && onScreen && onScreen->value) ? onScreen->value->meteredStops : 0.0f;
  const auto& mesh = meshes_[index(st.meshIndex)];
  if (mesh.value && uploadedMesh_ != st.meshIndex) {
    renderer.setMesh(*mesh.value);
    uploadedMesh_ = st.meshIndex;
  }
  const bool lit = display::usesImageBasedLighting(st.settings.material);
  const std::size_t i = index(st.probeIndex);
  if (lit && probe.value) requestLighting(i);
  if (lighting_[i].poll() && lighting_[i].failed)
    std::fprintf(stderr, "probe: %s: %s\n", probeNames_[i].c_str(), lighting_[i].error.c_str());
  if (lighting_[i].value && uploadedLighting_ != st.probeIndex && uploadedProbe_ == st.probeIndex) {
    renderer.setLighting(lighting_[i].value->hdr, &lighting_[i].value->ldr);
    uploadedLighting_ = st.probeIndex;
  }
  Shown shown;
  shown.lighting = !lit || uploadedLighting_ == st.probeIndex;
  // A failed probe or mesh counts as shown (the last good one stays on screen), so a script goes
  // on past it.
  const bool probeSettled =
      uploadedProbe_ == st.probeIndex || (probe.failed && uploadedProbe_ >= 0);
  const bool meshSettled = uploadedMesh_ == st.meshIndex || (mesh.failed && uploadedMesh_ >= 0);
  shown.settled = probeSettled && meshSettled && (shown.lighting || probe.failed);
  return shown;
}

}  // namespace probe::preview
