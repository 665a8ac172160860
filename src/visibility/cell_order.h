// Internal: the order spatial_order and the normals estimate's own order (normals_for_visibility.cpp)
// share: the points by the Morton code of their cell in a cube over their bounding box.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "pointvis/vec.h"

namespace pointvis::detail {

/// The points' indices sorted by the Morton code of their cell, in a cube over the bounding box
/// 2^cell_bits cells across (1 <= cell_bits <= 21); unusable points (a NaN or infinite coordinate)
/// last. Within a cell, with `hash_ties`, by a hash of the coordinates (so that the order depends
/// only on where the points are, and a cell's points stay as mixed as a shuffled file's; cell_bits
/// at most 10), then, and otherwise, by index. On `threads` threads (0 = all cores); the order is
/// the same whatever their number. Throws Error(bad_argument) for 2^32 - 1 points or more (the
/// indices are 32-bit).
std::vector<std::uint32_t> cell_order(std::span<const Vec3f> positions, int cell_bits, bool hash_ties, int threads);

}  // namespace pointvis::detail
