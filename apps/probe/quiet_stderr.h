// Some codecs under OpenImageIO (libpng among them) print their own messages to stderr before
// OpenImageIO turns the failure into an error we report. The command promises one clear line per
// bad file, so while a file is decoded, file descriptor 2 points at /dev/null; probe's own
// messages are printed after it is restored. PROBE_VERBOSE=1 in the environment keeps the
// libraries' output, for debugging. In a sanitizer build the sanitizers' reports go to the real
// stderr meanwhile (__sanitizer_set_report_fd): a report is the only message a process that a
// sanitizer stops leaves, and it must never be swallowed.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>

#if defined(PROBE_SANITIZED)
#include <sanitizer/common_interface_defs.h>
#endif

namespace probe::cli {

class QuietStderr {
 public:
  QuietStderr() {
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
#if defined(PROBE_SANITIZED)
    __sanitizer_set_report_fd(reinterpret_cast<void*>(static_cast<std::intptr_t>(saved_)));
#endif
  }
  ~QuietStderr() { restore(); }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  void restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
#if defined(PROBE_SANITIZED)
    __sanitizer_set_report_fd(reinterpret_cast<void*>(static_cast<std::intptr_t>(STDERR_FILENO)));
#endif
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
    saved_ = -1;
  }
  int saved_ = -1;
};

}  // namespace probe::cli
