// Large pixel buffers on transparent huge pages.
//
// On the machines probe runs on, touching fresh memory is the dominant cost of big buffers: a
// 100 MB image costs ~300 ms in 4 KB page faults, ~10 ms in 2 MB pages. Before a large vector is
// first written, its pages are marked MADV_HUGEPAGE (the kernel's "madvise" THP mode); where
// the kernel does not do huge pages this is a no-op.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace probe::detail {

inline void adviseHugePages(void* data, std::size_t bytes) {
  if (bytes < (std::size_t{4} << 20) || data == nullptr) return;
  const std::uintptr_t page = 4096;
  const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(data) & ~(page - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes + page - 1) & ~(page - 1);
  ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// Room for n elements: when v must grow, a fresh allocation (its old contents are dropped) whose
// pages are advised first. Nothing is written, so the pages cost no memory until the caller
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
