// Files opened on several threads at once, as loadBracket and the previewer's workers do.
// OpenImageIO 2.4.7 (Debian 12's) parses ICC profiles with state shared between threads
// (OpenImageIO issue #3756: ImageInput::open of files with ICC profiles on two threads crashes),
// so the probe_oiio module opens one file at a time; reading pixels stays parallel.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "probe/core/image_io.h"
#include "support/paths.h"

namespace probe {
namespace {

// Opens every file on its own thread, all at once, before anything else in the process has opened
// a file; exits 0 when the headers read twice of each file (files holds each twice, n apart) agree.
[[noreturn]] void openAllAtOnce(const std::vector<std::filesystem::path>& files) {
  alarm(60);  // the race also hung in the corrupted map: a hang ends as SIGALRM, not as a stuck CI
  std::atomic<int> ready{0}, wrong{0};
  std::vector<ImageHeader> got(files.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < files.size(); ++i)
    threads.emplace_back([&, i] {
      ++ready;
      while (ready.load() < static_cast<int>(files.size())) std::this_thread::yield();
      got[i] = readImageHeader(files[i]);
    });
  for (std::thread& t : threads) t.join();
  const std::size_t n = files.size() / 2;
  for (std::size_t i = 0; i < n; ++i)
    if (got[i].width != got[i + n].width || got[i].height != got[i + n].height ||
        got[i].width == 0 || got[i].attributes.size() != got[i + n].attributes.size())
      ++wrong;
  std::exit(wrong.load() == 0 ? 0 : 3);
}

TEST(ConcurrentOpen, FilesWithIccProfilesOpenedOnSeveralThreadsAtOnce) {
  // sculpture_garden's TIFFs carry ICC profiles. OpenImageIO 2.4.7 looked the profile's tag names
  // up with std::unordered_map::operator[], which inserts the names it does not know: the first
  // opens in a process, on several threads at once, raced on that insertion and crashed or hung
  // (in assemble_test, 3 runs in about 45 of a five-file bracket load on two threads). Each round
  // is a fresh process (a death test), so no earlier open has inserted the names already, and
  // opens 40 files on 40 threads started together. Without the module's lock round 15 crashed
  // (SIGSEGV) on the first try.
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::filesystem::path dir = test::sharedData() / "brackets/sculpture_garden";
  std::vector<std::filesystem::path> files;
  for (int copy = 0; copy < 2; ++copy)
    for (int k = 0; k < 4; ++k)
      for (int i = 1; i <= 5; ++i) files.push_back(dir / (std::to_string(i) + ".tif"));
        // A round is a fresh process, about 0.5 s in Release and 2 s under ASan: 40 rounds there
        // and 10 under the sanitizers, where the Release build's 40 stay the guard.
#if defined(__SANITIZE_ADDRESS__)
  constexpr int kRounds = 10;
#else
  constexpr int kRounds = 40;
#endif
  for (int round = 0; round < kRounds; ++round)
    EXPECT_EXIT(openAllAtOnce(files), ::testing::ExitedWithCode(0), "") << "round " << round;
}

}  // namespace
}  // namespace probe
