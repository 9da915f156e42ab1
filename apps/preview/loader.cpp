#include "preview/loader.h"

namespace probe::preview {

Loader::~Loader() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  if (worker_.joinable()) worker_.join();
}

int Loader::threadsStarted() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return started_;
}

void Loader::enqueue(std::function<void()> job) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    jobs_.push_back(std::move(job));
    if (!worker_.joinable()) {
      worker_ = std::thread([this] { run(); });
      ++started_;
    }
  }
  wake_.notify_one();
}

void Loader::run() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping, and every queued job has run
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job();  // a job's own exceptions go to its future (submit)
  }
}

}  // namespace probe::preview
