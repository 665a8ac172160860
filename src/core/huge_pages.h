// Internal: asking Linux for transparent huge pages behind a large std::vector before its first
// touch. A fresh buffer of N MiB costs N x 256 page faults with 4 KiB pages, and on a VM each fault
// is a trap to the hypervisor: on this project's 2-core VM about 10 us each, so for the 12 MB
// position array of a million points more time than copying the data in. With huge pages it is a
// handful of faults. Where the kernel says no (THP off, another OS) nothing changes but the speed.
// Buffers that need not be a std::vector use HugeArray (huge_array.h), which owns its mapping.
//
// A std::vector's storage comes from glibc, which serves a large request (128 KiB or more) with
// a mapping of its own and puts the data 16 bytes after the mapping's start; Linux (6.8 and
// later) places an anonymous mapping whose length is a whole number of 2 MiB on a 2 MiB boundary.
// So reserve_huge rounds the request up to where that mapping is whole huge pages, advises all of
// them, and collapses the first (glibc's header write has already faulted it in small pages)
// into a huge page at once. With another allocator or kernel only the buffer's aligned part is
// advised.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace pointvis::detail {

/// A count >= n of T whose allocation maps whole huge pages under glibc (see above): glibc's
/// mapping is the request plus its 16-byte chunk header rounded up to 4 KiB, so a request 32
/// bytes short of a multiple of 2 MiB maps exactly that multiple. Requests below 1 MiB stay.
template <class T>
std::size_t huge_capacity(std::size_t n) {
  constexpr std::size_t kHuge = std::size_t{2} << 20, kHeader = 32;
  const std::size_t bytes = n * sizeof(T);
  if (bytes < kHuge / 2) return n;
  const std::size_t mapped = (bytes + kHeader + kHuge - 1) / kHuge * kHuge;
  return std::max(n, (mapped - kHeader) / sizeof(T));
}

/// Advises huge pages for the 2 MiB blocks that [data, data + bytes) overlaps, where the part of
/// such a block outside the buffer lies in the buffer's own first or last 4 KiB page (so in its
/// allocation); other partial blocks are left out. A first block already partly faulted in is
/// collapsed into a huge page.
inline void advise_huge_pages(const void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes == 0) return;
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20, kPage = 4096;
  const auto begin = reinterpret_cast<std::uintptr_t>(data), end = begin + bytes;
  const std::uintptr_t below = begin & ~(kHuge - 1), above = (end + kHuge - 1) & ~(kHuge - 1);
  const bool first_whole = (begin & ~(kPage - 1)) == below;
  const bool last_whole = (((end - 1) | (kPage - 1)) + 1) == above;
  const std::uintptr_t lo = first_whole ? below : (begin + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t hi = last_whole ? above : end & ~(kHuge - 1);
  if (hi <= lo) return;
  madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#if defined(MADV_COLLAPSE)
  constexpr int kCollapse = MADV_COLLAPSE;
#else
  constexpr int kCollapse = 25;  // Linux 6.1's value; older kernels answer EINVAL, which changes nothing
#endif
  if (first_whole && begin != below) madvise(reinterpret_cast<void*>(lo), kHuge, kCollapse);
#else
  (void)data;
  (void)bytes;
#endif
}

/// v.reserve(n) for an empty `v`, with room rounded up as huge_capacity says and huge pages
/// advised behind the new storage.
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  if (v.capacity() >= n) return;
  v.reserve(huge_capacity<T>(n));
  advise_huge_pages(v.data(), v.capacity() * sizeof(T));
}

/// v.assign(n, value) into storage reserved as reserve_huge does (when v holds less than n).
template <class T>
void assign_huge(std::vector<T>& v, std::size_t n, const T& value = T{}) {
  reserve_huge(v, n);
  v.assign(n, value);
}

}  // namespace pointvis::detail
