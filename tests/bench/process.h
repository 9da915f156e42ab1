// Whole processes for the benchmarks: a user pays start-up, decode and write. fork for a child
// that runs a function (the parent must never have started a thread pool, whose workers a forked
// child would not have), fork + exec for a program.
#pragma once

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "bench_common.h"

namespace probe::bench {

struct ProcessRun {
  double seconds = 0;
  double peakMiB = 0;
  int status = -1;
};

// Runs `child` in a fresh process (fork; the child exits with its return value): wall time
// from the parent, peak resident memory from wait4's rusage.
inline ProcessRun inChild(const std::function<int()>& child) {
  std::fflush(stdout);
  const auto start = Clock::now();
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("benchmark: fork");
    return {};
  }
  if (pid == 0) {
    int code = 1;
    try {
      code = child();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "benchmark child: %s\n", e.what());
    }
    std::fflush(stdout);
    _exit(code);
  }
  ProcessRun run;
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  run.seconds = secondsSince(start);
  run.peakMiB = static_cast<double>(usage.ru_maxrss) / 1024.0;
  run.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

// Any program as its own process (exec), stdout and stderr to /dev/null.
inline ProcessRun programProcess(const std::string& program, const std::vector<std::string>& args) {
  return inChild([&] {
    std::vector<char*> argv;
    std::string path = program;
    argv.push_back(path.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr))
      return 1;
    execv(program.c_str(), argv.data());
    return 127;
  });
}

// `probe ARGS` as its own process.
inline ProcessRun probeProcess(const std::vector<std::string>& args) {
  return programProcess(PROBE_CLI, args);
}

}  // namespace probe::bench
