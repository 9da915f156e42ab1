// Large pixel buffers: fresh allocations, and transparent huge pages only when asked for.
//
// Touching fresh memory is a large part of reading and merging big images. Two kinds of machine
// disagree on what it costs:
//  - Firecracker-style VMs whose freed memory goes back to the host (free page reporting), as
//    the machines probe is measured on: the kernel hands out exactly that memory for huge pages,
//    and faulting it in costs the host's faults too. Nine 12 MP frames (324 MB): 4 KB pages
//    80-110 ms on two threads, every run; MADV_HUGEPAGE 40 ms when warm but 350-720 ms on the
//    first run after a big process freed its memory, which is how a command line runs.
//    `probe assemble` on nine 12 MP JPEGs: median 2.42 s advised, 2.09 s not (10 runs each).
//  - Bare metal or VMs that keep their memory: huge pages fault several times faster (an
//    earlier machine here: 100 MB in ~300 ms with 4 KB pages, ~10 ms with 2 MB pages).
// The default is the kernel's own (no advice: bounded cost everywhere); PROBE_HUGE_PAGES=1 in
// the environment marks big buffers MADV_HUGEPAGE (the kernel's "madvise" THP mode) on
// machines of the second kind. Where the kernel does not do huge pages it is a no-op.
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
    return v != nullptr && std::strcmp(v, "1") == 0;
  }();
  return asked;
}

inline void adviseHugePages(void* data, std::size_t bytes) {
  if (bytes < (std::size_t{4} << 20) || data == nullptr || !hugePagesAsked()) return;
  const std::uintptr_t page = 4096;
  const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(data) & ~(page - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes + page - 1) & ~(page - 1);
  ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// Room for n elements: when v must grow, a fresh allocation (its old contents are dropped) whose
// pages are advised first (when asked for). Nothing is written, so the pages cost no memory until the caller
// fills them (decoders grow into it band by band).
template <typename T>
void reserveBulk(std::vector<T>& v, std::size_t n) {
  if (n <= v.capacity()) return;
  std::vector<T>().swap(v);
  v.reserve(n);
  adviseHugePages(v.data(), n * sizeof(T));  // a no-op below 4 MB
}

// n value-initialised elements (reserveBulk first: what v held is not kept when it grows).
template <typename T>
void resizeBulk(std::vector<T>& v, std::size_t n) {
  reserveBulk(v, n);
  v.resize(n);
}

}  // namespace probe::detail
