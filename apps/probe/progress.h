// A one-line progress display on stderr, shown only when stderr is a terminal and not --quiet.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <string>

namespace probe::cli {

class Progress {
 public:
  Progress(int steps, bool quiet) : steps_(steps), enabled_(!quiet && ::isatty(STDERR_FILENO)) {}
  ~Progress() { done(); }
  void step(const std::string& what) {
    if (!enabled_) return;
    ++current_;
    constexpr int kWidth = 24;
    const int filled = steps_ > 0 ? kWidth * current_ / steps_ : kWidth;
    std::fprintf(stderr, "\r[%-*s] %d/%d %-40.40s", kWidth, std::string(filled, '=').c_str(),
                 current_, steps_, what.c_str());
    std::fflush(stderr);
  }
  void done() {
    if (enabled_ && current_ > 0) std::fprintf(stderr, "\r%80s\r", "");
    enabled_ = false;
  }

 private:
  int steps_;
  int current_ = 0;
  bool enabled_;
};

}  // namespace probe::cli
