// Internal: the thickness the surface tolerance uses, widened by layers of one surface farther
// apart than the finest neighbourhood reaches (layer_thickness.cpp says how and why).
#pragma once

#include <span>
#include <vector>

#include "normals/neighbour_grid.h"
#include "pointvis/point_cloud.h"

namespace pointvis::detail {

/// `thickness` (per input point) raised, point by point, to the spread across the surface of the
/// subsamples of every 4th, 16th, 64th and 256th point of `grid`'s order. `grid` holds
/// `positions` (cells from the median spacing `spacing`; nothing is widened when it is 0);
/// `scale_points[s]` and `scale_grids[s]`, where given, are the subsample of every 4^(s+1)-th point
/// and its grid (the estimate's own scales), the others are built here.
std::vector<float> widen_by_layers(std::span<const Vec3f> positions, std::span<const float> thickness,
                                   const NeighbourGrid& grid, double spacing,
                                   std::span<const std::vector<Vec3f>> scale_points,
                                   std::span<const NeighbourGrid> scale_grids, int threads);

}  // namespace pointvis::detail
