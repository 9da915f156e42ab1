#include "probe/core/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "parallel.h"

namespace probe {

int hardwareThreads() {
  static const int n = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return n;
}

int resolveThreads(int threads) { return threads == 0 ? hardwareThreads() : std::max(1, threads); }

namespace detail {
namespace {

// One call's chunks: claimed through `next` by whichever thread comes first.
struct Job {
  void (*chunk)(void*, int);
  void* context;
  int chunks;
  std::atomic<int> next{0};
  std::atomic<int> finished{0};
  std::atomic<int> active{0};  // pool workers inside work(): the job outlives them
  std::vector<std::exception_ptr> failures;
  std::mutex mutex;
  std::condition_variable allDone;

  // Runs chunks until none is left unclaimed; the one that finishes the last chunk says so.
  void work() {
    for (int c = next.fetch_add(1); c < chunks; c = next.fetch_add(1)) {
      try {
        chunk(context, c);
      } catch (...) {
        failures[c] = std::current_exception();
      }
      if (finished.fetch_add(1) + 1 == chunks) {
        const std::lock_guard<std::mutex> lock(mutex);
        allDone.notify_all();
      }
    }
  }
};

class Pool {
 public:
  static Pool& instance() {
    static Pool pool(hardwareThreads() - 1);
    return pool;
  }

  void run(Job& job, int helpers) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      for (int i = 0; i < helpers; ++i) queue_.push_back(&job);
    }
    if (helpers == 1)
      wake_.notify_one();
    else if (helpers > 1)
      wake_.notify_all();
    job.work();  // the caller works too: nesting never waits on an absent worker
    {
      // Entries for this job still queued are dropped: every chunk is claimed. After this no
      // worker can pick the job up, so `active` only falls.
      const std::lock_guard<std::mutex> queueLock(mutex_);
      queue_.erase(std::remove(queue_.begin(), queue_.end(), &job), queue_.end());
    }
    std::unique_lock<std::mutex> lock(job.mutex);
    job.allDone.wait(lock,
                     [&] { return job.finished.load() == job.chunks && job.active.load() == 0; });
  }

  int workers() const { return static_cast<int>(threads_.size()); }

  ~Pool() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

 private:
  explicit Pool(int workers) {
    for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { loop(); });
  }

  void loop() {
    for (;;) {
      Job* job = nullptr;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
        if (stop_) return;
        job = queue_.front();
        queue_.pop_front();
        job->active.fetch_add(1);  // under the queue's lock: run() sees it before it waits
      }
      job->work();
      const std::lock_guard<std::mutex> lock(job->mutex);
      job->active.fetch_sub(1);
      job->allDone.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job*> queue_;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace

void runChunks(int chunks, int threads, void (*chunk)(void*, int), void* context) {
  Job job;
  job.chunk = chunk;
  job.context = context;
  job.chunks = chunks;
  job.failures.resize(static_cast<std::size_t>(chunks));
  Pool& pool = Pool::instance();
  pool.run(job, std::min(std::min(chunks, threads) - 1, pool.workers()));
  for (const std::exception_ptr& failure : job.failures)
    if (failure) std::rethrow_exception(failure);
}

}  // namespace detail
}  // namespace probe
