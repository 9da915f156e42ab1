// Some codecs under OpenImageIO (libpng among them) print their own messages to stderr before
// OpenImageIO turns the failure into an error we report. The command promises one clear line per
// bad file, so while a file is decoded, file descriptor 2 points at /dev/null; probe's own
// messages are printed after it is restored. PROBE_VERBOSE=1 in the environment keeps the
// libraries' output, for debugging. A sanitizer build never silences stderr: a sanitizer's
// report is the only message a process it stops leaves. (Redirecting only the reports does not
// work: __sanitizer_set_report_fd reaches one runtime, and GCC links libasan and libubsan, whose
// UBSan reports then vanish.)
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace probe::cli {

#if defined(PROBE_SANITIZED)
inline constexpr bool kSilenceStderr = false;
#else
inline constexpr bool kSilenceStderr = true;
#endif

class QuietStderr {
 public:
  QuietStderr() {
    if (!kSilenceStderr) return;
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
