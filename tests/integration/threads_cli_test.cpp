// `--threads 1` means one thread, for every command that takes it: probe's own pool, OpenCV's
// loops and OpenEXR's codec threads included (someone running several jobs side by side on a
// farm node counts on it). Measured as the process's CPU time against its wall time: a process
// whose threads never ran side by side cannot use more CPU than wall time. (Before the fix,
// `probe assemble --align --threads 1` on Memorial used 1.3 s of CPU per second.) Timing, not a
// pass/fail figure: only the bound that a single thread cannot exceed is checked.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <chrono>
#include <string>
#include <vector>

#include "support/paths.h"
#include "support/run.h"
#include "support/temp_dir.h"

namespace probe::test {
namespace {

double cpuSecondsOfChildren() {
  rusage usage{};
  getrusage(RUSAGE_CHILDREN, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

struct Measured {
  RunResult run;
  double cpu = 0, wall = 0;
};

Measured measure(const std::vector<std::string>& args) {
  Measured m;
  const double cpu0 = cpuSecondsOfChildren();
  const auto t0 = std::chrono::steady_clock::now();
  m.run = runProbe(args);
  m.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m.cpu = cpuSecondsOfChildren() - cpu0;
  return m;
}

// One thread's CPU time is at most its wall time; the slack covers the shell that starts probe
// and the clocks' granularity (ticks of 1-10 ms), not a second thread: one that ran a tenth of
// the job beside the first would exceed it.
void expectOneThread(const std::vector<std::string>& args, const std::string& what) {
  const Measured m = measure(args);
  ASSERT_EQ(m.run.exitCode, 0) << what << ": " << m.run.err;
  EXPECT_LE(m.cpu, 1.03 * m.wall + 0.03)
      << what << ": " << m.cpu << " s of CPU in " << m.wall << " s";
  std::printf("%s: %.3f s of CPU in %.3f s\n", what.c_str(), m.cpu, m.wall);
}

TEST(Threads, AssembleAlignWithOneThreadRunsOnOne) {
  TempDir dir;
  expectOneThread({"assemble", "--list", (sharedData() / "memorial/exposures.txt").string(),
                   "--align", "--threads", "1", "-q", "-o", (dir / "memorial.exr").string()},
                  "probe assemble --align --threads 1");
}

TEST(Threads, EveryOtherCommandWithOneThreadRunsOnOne) {
  TempDir dir;
  const std::string city = (sharedData() / "probes/latlong/city.exr").string();
  expectOneThread(
      {"convert", city, "--size", "256", "--threads", "1", "-o", (dir / "city.ktx2").string()},
      "probe convert --threads 1");
  expectOneThread(
      {"prefilter", city, "--size", "64", "--threads", "1", "-o", (dir / "city.pre.ktx2").string()},
      "probe prefilter --threads 1");
  expectOneThread({"sh", city, "--threads", "1"}, "probe sh --threads 1");
  expectOneThread(
      {"simulate", city, "--stops", "-2,0,2", "--threads", "1", "-o", (dir / "bracket").string()},
      "probe simulate --threads 1");
  expectOneThread({"assemble", "--list", (dir / "bracket/exposures.txt").string(), "--threads", "1",
                   "-q", "-o", (dir / "merged.exr").string()},
                  "probe assemble --threads 1");
}

}  // namespace
}  // namespace probe::test
