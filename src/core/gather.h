// Internal: an array reordered through a list of indices, the step every pass that permutes or
// subsets per-point arrays takes (the spatial order, the viewer's progressive order, a view's
// subset of points).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

namespace pointvis::detail {

/// to[j] = from[order[j]] for every j of `order` (each an index into `from`).
template <class From>
auto gathered(const From& from, std::span<const std::uint32_t> order) {
  std::vector<std::remove_cvref_t<decltype(from[0])>> to(order.size());
  for (std::size_t j = 0; j < order.size(); ++j) to[j] = from[order[j]];
  return to;
}

}  // namespace pointvis::detail
