#pragma once
// Large buffers that a solve's first iterations write ask the kernel for 2 MB pages: with transparent huge
// pages in "madvise" mode (Debian's default) they would otherwise be faulted in 4 kB at a time. Anderson's
// buffers at 416k vertices with smooth rotations are 300 MB, and their faults were a tenth of a solve from
// rest (docs/PERFORMANCE.md, session 25). Not for the arrays every pass streams: in 2 MB pages the
// back-substitution and L-BFGS's recursion ran 2-4% slower. Call before the first write; a no-op where the
// kernel has no such pages.
#include <cstddef>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace arap {

inline constexpr std::size_t huge_page_bytes = std::size_t{1} << 21;

// The whole 2 MB pages inside [data, data + bytes), advised; true when there were some and the kernel took
// the advice.
inline bool advise_huge_pages(const void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  const auto begin = (reinterpret_cast<std::uintptr_t>(data) + huge_page_bytes - 1) & ~(huge_page_bytes - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(huge_page_bytes - 1);
  return end > begin && madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE) == 0;
#else
  (void)data, (void)bytes;
  return false;
#endif
}

// An Eigen vector (or anything with size, resize and data) sized to n, its storage advised when it is new.
template <class Vector, class Index>
void resize_for_writes(Vector& v, Index n) {
  if (v.size() == n) return;
  v.resize(n);
  advise_huge_pages(v.data(), sizeof(*v.data()) * static_cast<std::size_t>(n));
}

}  // namespace arap
