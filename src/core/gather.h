// Internal: an array reordered through a list of indices, the step every pass that permutes or
// subsets per-point arrays takes (the spatial order, the viewer's progressive order, a view's
// subset of points).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include "core/parallel_for.h"
#include "core/prefault.h"

namespace pointvis::detail {

/// to[j] = from[order[j]] for every j of `order` (each an index into `from`), on `threads`
/// threads (0 = all cores). An order that shuffles (the spatial order of a file in any other
/// order) reads `from` at random, a cache miss per entry: each range prefetches the entry
/// kGatherAhead places ahead, so the misses overlap instead of following one another, and the
/// ranges run on several threads. 10^6 positions and normals in a random file order, spatially
/// ordered (reorder_points): 66 ms in one plain loop each, 8-16 ms like this on 2 threads.
inline constexpr std::size_t kGatherAhead = 16;
template <class From>
auto gathered(const From& from, std::span<const std::uint32_t> order, int threads = 0) {
  std::vector<std::remove_cvref_t<decltype(from[0])>> to;
  resize_huge_prefaulted(to, order.size(), threads);
  parallel_ranges(order.size(), threads, std::size_t{1} << 14, [&](std::size_t begin, std::size_t end) {
    for (std::size_t j = begin; j < end; ++j) {
      if (j + kGatherAhead < end) __builtin_prefetch(&from[order[j + kGatherAhead]]);
      to[j] = from[order[j]];
    }
  });
  return to;
}

}  // namespace pointvis::detail
