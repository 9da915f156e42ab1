// setProcessThreads (probe/core/parallel.h) and the sizing of OpenEXR's pool (exr_input.h): the
// third-party pools that are process-wide.
#include <ImfThreading.h>

#include <atomic>
#include <mutex>
#include <opencv2/core/utility.hpp>

#include "exr_input.h"
#include "probe/core/parallel.h"

namespace probe {
namespace {

std::mutex exrMutex;
int exrThreads = 0;  // setProcessThreads' count, 0 (one per hardware thread) unless given
std::atomic<bool> exrStarted{false};

// OpenEXR's workers for a count: 0 decodes and encodes on the calling thread; otherwise n
// workers (the caller waits on them).
int openExrWorkers(int threads) {
  const int n = resolveThreads(threads);
  return n == 1 ? 0 : n;
}

}  // namespace

void setProcessThreads(int threads) {
  const int n = resolveThreads(threads);
  // OpenCV: 0 runs its loops on the calling thread alone; n > 1 lets n threads run them.
  cv::setNumThreads(n == 1 ? 0 : n);
  // OpenEXR's pool is started on the first EXR read or write (a job without EXR files starts
  // none); one already started is resized now.
  const std::lock_guard<std::mutex> lock(exrMutex);
  exrThreads = n;
  if (exrStarted) Imf::setGlobalThreadCount(openExrWorkers(exrThreads));
}

void detail::useOpenExrThreads() {
  if (exrStarted.load()) return;
  const std::lock_guard<std::mutex> lock(exrMutex);
  if (exrStarted) return;
  Imf::setGlobalThreadCount(openExrWorkers(exrThreads));
  exrStarted = true;
}

}  // namespace probe
