// Some codecs under OpenImageIO (libpng among them) print their own messages to stderr before
// OpenImageIO turns the failure into an error we report. The command promises one clear line per
// bad file, so while a file is decoded, file descriptor 2 points at /dev/null; probe's own
// messages are printed after it is restored. PROBE_VERBOSE=1 in the environment keeps the
// libraries' output, for debugging. A sanitizer build never silences stderr: a sanitizer's
// report is the only message a process it stops leaves.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

#if defined(__SANITIZE_ADDRESS__) || defined(PROBE_SANITIZED)
#define PROBE_QUIET_STDERR 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define PROBE_QUIET_STDERR 0
#endif
#endif
#ifndef PROBE_QUIET_STDERR
#define PROBE_QUIET_STDERR 1
#endif

namespace probe::cli {

class QuietStderr {
 public:
  QuietStderr() {
    if (!PROBE_QUIET_STDERR) return;
    const char* verbose = std::getenv("PROBE_VERBOSE");
    if (verbose && *verbose && *verbose != '0') return;
    std::fflush(stderr);
    saved_ = ::dup(STDERR_FILENO);
    const int devnull = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (saved_ < 0 || devnull < 0 || ::dup2(devnull, STDERR_FILENO) < 0) {
      if (devnull >= 0) ::close(devnull);
      restore();
      return;
    }
    ::close(devnull);
  }
  ~QuietStderr() { restore(); }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  void restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
    saved_ = -1;
  }
  int saved_ = -1;
};

}  // namespace probe::cli
