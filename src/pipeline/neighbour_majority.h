// Internal: a noisy cloud's view mask decided by each point's neighbours along the surface
// (neighbour_majority.cpp says why).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace pointvis::detail {

/// Per point: 1 where it is in the view (`in_view`) and more than half of its `per_point`
/// neighbours (`neighbours`, CloudNormals::neighbours, the point itself among them) are visible in
/// `mask`; else 0. All three in one order (the points').
std::vector<std::uint8_t> neighbour_majority(std::span<const std::uint8_t> mask, std::span<const std::uint8_t> in_view,
                                             std::span<const std::uint32_t> neighbours, std::size_t per_point);

}  // namespace pointvis::detail
