// Internal: how much of a cloud's surface is sampled much more sparsely than its typical point,
// from the spacing estimate's sample (point_spacing.cpp); it decides whether surface mode works out
// a spacing per point for a cloud with normals (pipeline/uneven_spacing.cpp).
#pragma once

#include <span>

#include "pointvis/vec.h"

namespace pointvis::detail {

/// Over the points estimate_point_spacing samples (its default draws), each one's count of points
/// within 12 `spacing`s: the fraction of the surface's area (each sample standing for 1 / its count
/// of it) where the count is at most a quarter of the median count (the spacing twice the typical
/// or more). Counts below 3 are outliers, not surface, and left out. About 0 on an even sample of a
/// surface, 0.5 where one half of it is 10x sparser than the other. 0 for fewer than 20 usable
/// points or no spacing.
double sampled_sparse_area(std::span<const Vec3f> positions, double spacing, int threads);

}  // namespace pointvis::detail
