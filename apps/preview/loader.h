// The previewer's loader: one worker thread that runs the jobs given to it (probe and mesh
// loads, --watch reloads, the pbr lighting) in order, a queue in front of it. However many
// files are dropped or reloaded in a long session, it holds one thread; it is started on the
// first job and joined when the loader is destroyed, after the jobs still queued have run (each
// job's result goes to a future that a caller may still wait on).
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>
#include <utility>

namespace probe::preview {

class Loader {
 public:
  Loader() = default;
  Loader(const Loader&) = delete;
  Loader& operator=(const Loader&) = delete;
  ~Loader();

  // `work` on the worker, after the jobs before it: its result, or what it threw, through the
  // future.
  template <class Work>
  auto submit(Work work) -> std::future<decltype(work())> {
    using Result = decltype(work());
    auto promise = std::make_shared<std::promise<Result>>();
    std::future<Result> future = promise->get_future();
    enqueue([promise, work = std::move(work)]() mutable {
      try {
        if constexpr (std::is_void_v<Result>) {
          work();
          promise->set_value();
        } else {
          promise->set_value(work());
        }
      } catch (...) {
        promise->set_exception(std::current_exception());
      }
    });
    return future;
  }

  // Threads the loader has started (0 before its first job, 1 after): for tests.
  int threadsStarted() const;

 private:
  void enqueue(std::function<void()> job);
  void run();

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  bool stopping_ = false;
  int started_ = 0;
  std::thread worker_;
};

}  // namespace probe::preview
