// The previewer's probes and meshes: those given and those dropped on the window, each loaded on
// the loader (loader.h) while the window stays responsive; --watch reloads; the pbr materials'
// lighting, made the first time a probe is shown with one of them; and the selected ones put on
// the renderer once they are there (GL uploads stay on the render thread). No window: a load
// that leaves nothing to show is returned, and the viewer closes the window.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <exception>
#include <filesystem>
#include <future>
#include <optional>
#include <string>
#include <vector>

#include "preview/controls.h"
#include "preview/environment.h"
#include "preview/loader.h"
#include "preview/mesh.h"
#include "preview/renderer.h"
#include "preview/viewer.h"

namespace probe::preview {

// A value on its way from the loader: pending, then a value or an error.
template <class T>
struct Loading {
  std::future<T> future;
  std::optional<T> value;
  std::string error;
  bool failed = false;
  bool pending() const { return future.valid(); }
  // Takes the result when it is there; returns true once.
  bool poll() {
    if (!future.valid() || future.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
      return false;
    try {
      value = future.get();
    } catch (const std::exception& e) {
      error = e.what();
      failed = true;
    }
    return true;
  }
};

// The pbr materials' lighting of one probe: HDR, then the LDR side's.
struct LightingPair {
  ImageBasedLighting hdr, ldr;
};

class Assets {
 public:
  // `options` and `controls` must outlive it; the controls' probe and mesh indices select.
  Assets(const ViewerOptions& options, Controls& controls);

  // The probes and meshes given, on the loader in order, probes and meshes taking turns: the
  // first probe and the first mesh come first.
  void startLoading();
  // Takes the loads that have finished and, with --watch, reloads the probe on screen when its
  // file changed. Returns false when the first probe or mesh failed before anything was on
  // screen: there is nothing to show.
  bool poll();
  // Files dropped on the window: each image (or KTX2) is a probe, anything else a mesh.
  void drop(const std::vector<std::string>& files);

  // What a frame can show once `show` has put it on the renderer.
  struct Shown {
    bool lighting = false;  // the material needs no lighting, or the probe's is on the renderer
    // The selected probe, mesh and lighting are on the renderer, or failed while an earlier one
    // stays: a script goes on.
    bool settled = false;
  };
  // Puts the selected probe, mesh and lighting on the renderer once they are loaded (starting the
  // lighting when a lit material first needs it), and sets the base exposure from the probe on
  // screen (with --meter).
  Shown show(Renderer& renderer);

  // 1 once a probe or mesh has failed to load (a failed lighting is a line on stderr).
  int exitCode() const { return exitCode_; }

  // For the overlay: the probes and meshes by index, with the names they were given by.
  std::size_t probeCount() const { return probes_.size(); }
  const Loading<PreparedEnvironment>& probe(int i) const { return probes_[index(i)]; }
  const std::string& probeName(int i) const { return probeNames_[index(i)]; }
  const Loading<MeshData>& mesh(int i) const { return meshes_[index(i)]; }
  const std::string& meshName(int i) const { return meshNames_[index(i)]; }
  const Loading<LightingPair>& lighting(int i) const { return lighting_[index(i)]; }
  // The last --watch reload's error; empty once one succeeds.
  const std::string& reloadError() const { return reloadError_; }

 private:
  // A probe file's time and size when its load started.
  struct Stamp {
    std::filesystem::file_time_type time{};
    std::uintmax_t size = 0;
    bool valid = false;
    bool operator==(const Stamp&) const = default;
  };
  static Stamp stampOf(const std::string& file);
  static std::size_t index(int i) { return static_cast<std::size_t>(i); }
  std::future<PreparedEnvironment> loadProbeFile(const std::string& file);
  void pollLoading();
  void watchProbes();
  void fail(const std::string& message, bool nothingToShow);
  void requestLighting(std::size_t i);

  const ViewerOptions& o_;
  Controls& controls_;
  // Deques: a dropped file adds one, and a worker may hold a reference to another meanwhile.
  std::deque<Loading<PreparedEnvironment>> probes_;
  std::deque<Loading<MeshData>> meshes_;
  std::vector<std::string> probeNames_, meshNames_;  // those given, then those dropped
  // --watch: each probe file's stamp when its load started, and a reload in flight.
  std::deque<Stamp> stamps_;
  std::deque<Loading<PreparedEnvironment>> reloads_;
  std::chrono::steady_clock::time_point lastWatch_{};
  std::string reloadError_;
  std::deque<Loading<LightingPair>> lighting_;
  int uploadedProbe_ = -1, uploadedMesh_ = -1, uploadedLighting_ = -1;
  int exitCode_ = 0;
  bool nothingToShow_ = false;
  Loader loader_;  // last: joined first, before the state its jobs' futures feed
};

}  // namespace probe::preview
