#include "core/prefault.h"

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/parallel_for.h"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace pointvis::detail {

void prefault_for_writing(std::initializer_list<ByteRange> ranges, int threads) {
#if defined(__linux__) && defined(MADV_POPULATE_WRITE)
  if (resolved_threads(threads) < 2) return;
  constexpr std::uintptr_t kPage = 4096, kPiece = std::uintptr_t{2} << 20;
  struct Piece {
    std::uintptr_t begin, end;
  };
  std::vector<Piece> pieces;
  for (const ByteRange& r : ranges) {
    if (r.data == nullptr || r.size < kPrefaultFrom) continue;
    const auto first = reinterpret_cast<std::uintptr_t>(r.data) & ~(kPage - 1);
    const std::uintptr_t last = (reinterpret_cast<std::uintptr_t>(r.data) + r.size + kPage - 1) & ~(kPage - 1);
    for (std::uintptr_t at = first; at < last;) {
      const std::uintptr_t next = std::min(last, (at & ~(kPiece - 1)) + kPiece);
      pieces.push_back({at, next});
      at = next;
    }
  }
  if (pieces.empty()) return;
  on_threads(threads, [&] {
    tbb::parallel_for(std::size_t{0}, pieces.size(), [&](std::size_t k) {
      // Advice: where it fails (an older kernel's EINVAL), the first write faults the pages in.
      ::madvise(reinterpret_cast<void*>(pieces[k].begin), pieces[k].end - pieces[k].begin, MADV_POPULATE_WRITE);
    });
  });
#else
  (void)ranges;
  (void)threads;
#endif
}

}  // namespace pointvis::detail
