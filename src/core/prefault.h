// Internal: the first touch of large fresh buffers, spread over the cores.
//
// Why: a page of fresh memory is cleared by the kernel on the thread that first touches it, and
// a one-view command touches some 40-50 MB of it (the cloud's arrays as they are read, the
// view's images). On this project's 2-core VM that clearing was a third of the command's CPU
// time, on one thread where the first touch is a serial copy or fill (the PLY reader's append,
// an image's initial fill): perf, `pointvis visible` on 10^6 points with normals, one view.
// Faulting the pages in from several threads first, in whole 2 MiB pieces so that no two threads
// clear the same huge page, lets the clearing run in parallel; what the buffer holds does not
// change.
#pragma once

#include <cstddef>
#include <initializer_list>
#include <vector>

#include "core/huge_pages.h"

namespace pointvis::detail {

/// A buffer's bytes: its first and how many.
struct ByteRange {
  void* data;
  std::size_t size;
};

/// Faults in every page of each range writable, the ranges' 2 MiB pieces spread over `threads`
/// threads (0 = all cores), leaving their contents as they are (Linux 5.14 and later:
/// MADV_POPULATE_WRITE).
/// Each range must lie in memory this process holds (a whole allocation or part of one); the
/// pages at its ends are rounded out to whole 4 KiB pages, which lie in the same mapping. Does
/// nothing for ranges under kPrefaultFrom, on one thread, or where the kernel does not know the
/// advice: the buffer's first write then faults its pages in, as without this.
void prefault_for_writing(std::initializer_list<ByteRange> ranges, int threads = 0);

/// Below this many bytes a range is left to its first write.
inline constexpr std::size_t kPrefaultFrom = std::size_t{4} << 20;

/// v.resize(n) for an empty `v` (the readers' arrays, a gather's), into storage reserved as
/// reserve_huge does whose pages are faulted in on `threads` threads (0 = all cores) first, so the
/// resize's zero-fill and the writes after it touch memory already there.
template <class T>
void resize_huge_prefaulted(std::vector<T>& v, std::size_t n, int threads = 0) {
  reserve_huge(v, n);
  prefault_for_writing({{v.data(), n * sizeof(T)}}, threads);
  v.resize(n);
}

}  // namespace pointvis::detail
