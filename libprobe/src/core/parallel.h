// parallelFor over the library's persistent pool (probe/core/parallel.h states the rules).
#pragma once

#include <algorithm>
#include <exception>
#include <utility>

#include "probe/core/parallel.h"

namespace probe::detail {

// Runs chunk(context, c) for c in [0, chunks) on the pool, the caller included, at most
// min(chunks, threads) at once, each chunk taken by whichever of them is free; rethrows the
// lowest failing chunk's exception.
void runChunks(int chunks, int threads, void (*chunk)(void* context, int c), void* context);

// body(i) for i in [0, count) on resolveThreads(threads) threads, in that many contiguous
// chunks; each chunk stops at its first failure.
template <typename Body>
void parallelFor(int count, int threads, Body&& body) {
  if (count <= 0) return;
  const int chunks = std::max(1, std::min(resolveThreads(threads), count));
  if (chunks == 1) {
    for (int i = 0; i < count; ++i) body(i);
    return;
  }
  struct Context {
    Body* body;
    int count, chunks;
  } context{&body, count, chunks};
  runChunks(
      chunks, chunks,
      [](void* p, int c) {
        auto& ctx = *static_cast<Context*>(p);
        const int begin = static_cast<int>(static_cast<long>(ctx.count) * c / ctx.chunks);
        const int end = static_cast<int>(static_cast<long>(ctx.count) * (c + 1) / ctx.chunks);
        for (int i = begin; i < end; ++i) (*ctx.body)(i);
      },
      &context);
}

// body(i) for i in [0, count) on resolveThreads(threads) threads, each index taken by whichever
// thread is free (for a few tasks of uneven cost, where contiguous chunks would leave a thread
// idle); every index runs, and the lowest failing index's exception is rethrown.
template <typename Body>
void parallelForEach(int count, int threads, Body&& body) {
  if (count <= 0) return;
  const int most = std::max(1, std::min(resolveThreads(threads), count));
  if (most == 1) {
    std::exception_ptr first;
    for (int i = 0; i < count; ++i) {
      try {
        body(i);
      } catch (...) {
        if (!first) first = std::current_exception();
      }
    }
    if (first) std::rethrow_exception(first);
    return;
  }
  runChunks(
      count, most, [](void* p, int i) { (*static_cast<Body*>(p))(i); }, &body);
}

}  // namespace probe::detail
