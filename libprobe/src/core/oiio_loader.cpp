// Opens the probe_oiio module on first use (see oiio_module.h for why it is a module).
#include <dlfcn.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "oiio_module.h"
#include "probe/core/error.h"

#ifndef PROBE_OIIO_MODULE_NAME
#error "PROBE_OIIO_MODULE_NAME (the module's file name) is set by libprobe/CMakeLists.txt"
#endif
#if !defined(PROBE_OIIO_MODULE_BUILD_PATH) || !defined(PROBE_OIIO_MODULE_FROM_BINDIR) || \
    !defined(PROBE_OIIO_MODULE_INSTALL_DIR)
#error "the module's build and install paths are set by libprobe/CMakeLists.txt"
#endif

namespace probe::detail::oiio {
namespace {
namespace fs = std::filesystem;

std::atomic<bool> loaded{false};

// Where to look, in order: $PROBE_OIIO_MODULE; beside the running executable (the build tree's
// bin/); where an installed executable's prefix keeps it (LIBDIR/probe, relative to BINDIR);
// the configured install prefix; this build tree.
fs::path modulePath() {
  if (const char* env = std::getenv("PROBE_OIIO_MODULE"); env && *env) return env;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  std::vector<fs::path> candidates;
  if (!ec) {
    candidates.push_back(self.parent_path() / PROBE_OIIO_MODULE_NAME);
    candidates.push_back(self.parent_path() / PROBE_OIIO_MODULE_FROM_BINDIR /
                         PROBE_OIIO_MODULE_NAME);
  }
  candidates.push_back(fs::path(PROBE_OIIO_MODULE_INSTALL_DIR) / PROBE_OIIO_MODULE_NAME);
  for (const fs::path& candidate : candidates)
    if (fs::is_regular_file(candidate, ec)) return candidate;
  return PROBE_OIIO_MODULE_BUILD_PATH;
}

const Module& open() {
  const fs::path path = modulePath();
  // RTLD_LOCAL: OpenImageIO's hundreds of libraries stay out of the global symbol scope.
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = ::dlerror();
    throw Error(path, std::string("cannot open probe's OpenImageIO module (needed for this file's "
                                  "format): ") +
                          (why ? why : "unknown error"));
  }
  using Entry = const Module* (*)();
  auto entry = reinterpret_cast<Entry>(::dlsym(handle, "probe_oiio_module"));
  const Module* module = entry ? entry() : nullptr;
  if (!module || module->interfaceVersion != kInterfaceVersion)
    throw Error(path, "is not this build's OpenImageIO module (rebuild probe)");
  loaded.store(true);
  return *module;
}

}  // namespace

const Module& module() {
  static const Module& m = open();  // a failed open throws and is tried again next time
  return m;
}

bool moduleLoaded() { return loaded.load(); }

}  // namespace probe::detail::oiio
