// The execution layer (probe/core/parallel.h): one persistent pool, one threads value per call.
#include "core/parallel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace probe {
namespace {

TEST(Parallel, EveryIndexRunsOnceWhateverTheThreadCount) {
  for (int threads : {0, 1, 2, 3, 7, 64}) {
    for (int count : {0, 1, 5, 1000}) {
      std::vector<int> hits(static_cast<std::size_t>(count), 0);
      detail::parallelFor(count, threads, [&](int i) { ++hits[static_cast<std::size_t>(i)]; });
      EXPECT_EQ(std::count(hits.begin(), hits.end(), 1), count)
          << "threads " << threads << ", count " << count;
    }
  }
}

// At most `threads` bodies run at once, and with more than one thread the pool's workers help
// (measured: the distinct threads that ran a chunk).
TEST(Parallel, AtMostTheGivenThreadsRunAtOnce) {
  for (int threads : {1, 2, 3}) {
    std::atomic<int> running{0}, peak{0};
    std::mutex mutex;
    std::set<std::thread::id> ids;
    detail::parallelFor(12, threads, [&](int) {
      const int now = ++running;
      int seen = peak.load();
      while (now > seen && !peak.compare_exchange_weak(seen, now)) {
      }
      {
        const std::lock_guard<std::mutex> lock(mutex);
        ids.insert(std::this_thread::get_id());
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      --running;
    });
    EXPECT_LE(peak.load(), threads) << "threads " << threads;
    EXPECT_LE(static_cast<int>(ids.size()), threads);
    if (threads == 1) {
      EXPECT_EQ(ids.size(), 1u);
    }
  }
  EXPECT_EQ(resolveThreads(0), hardwareThreads());
  EXPECT_EQ(resolveThreads(5), 5);
  EXPECT_EQ(resolveThreads(-3), 1);
}

// A chunk may itself run a parallelFor (the caller of each call works on it, so nesting never
// waits for a worker that is busy outside).
TEST(Parallel, CallsNest) {
  std::vector<std::atomic<int>> cells(64 * 32);
  detail::parallelFor(64, 0, [&](int i) {
    detail::parallelFor(32, 0, [&](int j) { ++cells[static_cast<std::size_t>(i * 32 + j)]; });
  });
  for (auto& c : cells) ASSERT_EQ(c.load(), 1);
}

// The lowest failing chunk's exception is the one rethrown, whatever the thread count, and only
// after every chunk has ended.
TEST(Parallel, TheLowestFailureIsRethrown) {
  for (int threads : {1, 2, 4}) {
    std::atomic<int> ran{0};
    try {
      detail::parallelFor(100, threads, [&](int i) {
        ++ran;
        if (i == 10 || i == 90) throw std::runtime_error("index " + std::to_string(i));
      });
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "index 10") << "threads " << threads;
    }
    EXPECT_GE(ran.load(), 11);
  }
}

// parallelForEach: every index once, at most `threads` at once, and every index runs even where
// some fail (the lowest failure is rethrown), whatever the thread count.
TEST(Parallel, ForEachRunsEveryIndexOnceOnAtMostTheGivenThreads) {
  for (int threads : {0, 1, 2, 3, 64}) {
    for (int count : {0, 1, 5, 40}) {
      std::vector<std::atomic<int>> hits(static_cast<std::size_t>(count));
      std::atomic<int> running{0}, peak{0};
      detail::parallelForEach(count, threads, [&](int i) {
        const int now = ++running;
        int seen = peak.load();
        while (now > seen && !peak.compare_exchange_weak(seen, now)) {
        }
        ++hits[static_cast<std::size_t>(i)];
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        --running;
      });
      for (int i = 0; i < count; ++i)
        EXPECT_EQ(hits[static_cast<std::size_t>(i)].load(), 1)
            << "threads " << threads << ", index " << i;
      EXPECT_LE(peak.load(), resolveThreads(threads)) << "threads " << threads;
    }
    std::atomic<int> ran{0};
    try {
      detail::parallelForEach(30, threads, [&](int i) {
        ++ran;
        if (i == 7 || i == 20) throw std::runtime_error("index " + std::to_string(i));
      });
      ADD_FAILURE() << "no exception, threads " << threads;
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "index 7") << "threads " << threads;
    }
    EXPECT_EQ(ran.load(), 30) << "threads " << threads;
  }
}

}  // namespace
}  // namespace probe
