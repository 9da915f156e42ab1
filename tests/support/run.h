// Runs the built `probe` command and captures what it printed, for end-to-end tests.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "support/temp_dir.h"

#ifndef PROBE_CLI
#error "PROBE_CLI must be defined by the build"
#endif

namespace probe::test {

struct RunResult {
  int exitCode = -1;
  std::string out;
  std::string err;
  // stderr's lines. A sanitizer build of probe does not silence the codecs (so that a
  // sanitizer's report is never swallowed, apps/probe/quiet_stderr.h): there, and only there, the
  // lines libpng prints itself are left out, so that "one line per bad file" is still checked.
  std::vector<std::string> errLines() const {
    std::vector<std::string> lines;
    std::string line;
    auto keep = [&] {
#if defined(PROBE_SANITIZED)
      if (line.rfind("libpng ", 0) == 0) return;
#endif
      lines.push_back(line);
    };
    for (char c : err) {
      if (c == '\n') {
        keep();
        line.clear();
      } else {
        line += c;
      }
    }
    if (!line.empty()) keep();
    return lines;
  }
};

inline std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// `probe ARGS...`, run through the shell with stdout and stderr captured to files; `wrapper`
// goes in front (e.g. {"xvfb-run", "-a"} for a window on a virtual display).
inline RunResult runProbe(const std::vector<std::string>& args,
                          const std::vector<std::string>& wrapper = {}) {
  TempDir capture;
  std::string command;
  for (const auto& w : wrapper) command += shellQuote(w) + " ";
  command += shellQuote(PROBE_CLI);
  for (const auto& a : args) command += " " + shellQuote(a);
  command += " </dev/null >" + shellQuote((capture / "out").string()) + " 2>" +
             shellQuote((capture / "err").string());
  const int status = std::system(command.c_str());
  RunResult result;
  result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = readBytes(capture / "out");
  result.err = readBytes(capture / "err");
  return result;
}

}  // namespace probe::test
