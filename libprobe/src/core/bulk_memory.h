// Large pixel buffers: fresh allocations, advised to transparent huge pages.
//
// Touching fresh memory is a large part of reading, converting and merging big images here
// (every 4 KB page of a buffer costs a fault, and on a VM the host's too). Buffers of 4 MB and
// more are marked MADV_HUGEPAGE (the kernel's "madvise" THP mode; a no-op where the kernel does
// no huge pages), so they fault 2 MB at a time. Measured on the 2-core development VM
// (2026-12-25, whole processes, alternating, each run after a 2 GB process had written and freed
// its memory, the case a command line meets):
//  - 4096 x 2048 .hdr -> 1024 RGBA16F KTX2 (`probe convert`): 0.93-0.94 s with 4 KB pages,
//    0.65-0.84 s advised;
//  - nine 12 MP JPEGs (`probe assemble`): 1.85-1.93 s with 4 KB pages, 1.54-1.71 s advised.
// An earlier round on the same kind of VM measured the opposite for the bracket (2.42 s advised
// against 2.09 s: its huge pages cost 350-720 ms on the first run after a big process freed its
// memory, where free page reporting had handed it back to the host), so the default was 4 KB
// pages from a0abac3 until this round; that made the 4K conversion 0.66 -> 1.0 s. The cost
// depends on the host: PROBE_HUGE_PAGES=0 in the environment turns the advice off.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace probe::detail {

inline bool hugePagesAsked() {
  static const bool asked = [] {
    const char* v = std::getenv("PROBE_HUGE_PAGES");
    return v == nullptr || std::strcmp(v, "0") != 0;
  }();
  return asked;
}

inline void adviseHugePages(void* data, std::size_t bytes) {
  if (bytes < (std::size_t{4} << 20) || data == nullptr || !hugePagesAsked()) return;
  const std::uintptr_t page = 4096;
  const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(data) & ~(page - 1);
  const std::uintptr_t end =
      (reinterpret_cast<std::uintptr_t>(data) + bytes + page - 1) & ~(page - 1);
  ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// Room for n elements: when v must grow, a fresh allocation (its old contents are dropped) whose
// pages are advised first (unless PROBE_HUGE_PAGES=0). Nothing is written, so the pages cost no
// memory until the caller fills them (decoders grow into it band by band).
template <typename T, typename A>
void reserveBulk(std::vector<T, A>& v, std::size_t n) {
  if (n <= v.capacity()) return;
  std::vector<T, A>().swap(v);
  v.reserve(n);
  adviseHugePages(v.data(), n * sizeof(T));  // a no-op below 4 MB
}

// n value-initialised elements (reserveBulk first: what v held is not kept when it grows).
template <typename T, typename A>
void resizeBulk(std::vector<T, A>& v, std::size_t n) {
  reserveBulk(v, n);
  v.resize(n);
}

}  // namespace probe::detail
