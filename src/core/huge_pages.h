// Internal: asking Linux for transparent huge pages behind a large buffer before its first touch.
// A fresh buffer of N MiB costs N x 256 page faults with 4 KiB pages, and on a VM each fault is a
// trap to the hypervisor: for the 12 MB position array of a million points that was more time than
// copying the data in. With huge pages it is a handful of faults. Where the kernel says no (THP
// off, another OS) nothing changes but the speed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace pointvis::detail {

/// Advises huge pages for the 2 MiB-aligned part of [data, data + bytes).
inline void advise_huge_pages(const void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t lo = (begin + kHuge - 1) & ~(kHuge - 1), hi = (begin + bytes) & ~(kHuge - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

/// v.reserve(n) for an empty `v`, with huge pages advised behind the new storage (below 2 MiB the
/// advice cannot apply and is skipped).
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  if (v.capacity() >= n) return;
  v.reserve(n);
  advise_huge_pages(v.data(), n * sizeof(T));
}

}  // namespace pointvis::detail
