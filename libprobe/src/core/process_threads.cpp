// setProcessThreads (probe/core/parallel.h): the third-party pools that are process-wide.
#include <ImfThreading.h>

#include <atomic>
#include <opencv2/core/utility.hpp>

#include "probe/core/parallel.h"

namespace probe {
namespace {
std::atomic<int> configured{-1};
}

void setProcessThreads(int threads) {
  const int n = resolveThreads(threads);
  configured = threads < 0 ? 1 : threads;
  // OpenCV: 0 runs its loops on the calling thread alone; n > 1 lets n threads run them.
  cv::setNumThreads(n == 1 ? 0 : n);
  // OpenEXR: 0 workers decode and encode on the calling thread; otherwise n workers (the caller
  // waits on them).
  Imf::setGlobalThreadCount(n == 1 ? 0 : n);
}

int processThreads() { return configured.load(); }

}  // namespace probe
