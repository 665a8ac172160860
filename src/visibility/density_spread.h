// Internal: how much of a cloud's surface is sampled much more sparsely than its typical point,
// and how far its points lie off the tangent planes of their given normals, from the spacing
// estimate's sample (point_spacing.cpp); they decide whether surface mode works out a spacing per
// point, or measures the cloud as a noisy one, for a cloud with normals (pipeline/given_cloud.cpp).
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

/// What one pass over that sample says about a cloud's surface.
struct SampledSurface {
  /// sampled_sparse_area's fraction.
  double sparse_area = 0;
  /// With normals (one per point): the median, pooled over the sample points that have a usable
  /// normal and the points within 1.5 `spacing`s of each (those the pass counts: every stride-th
  /// one in a large cloud), of the point's distance from the sample point's tangent plane, in
  /// spacings. How far the points lie off the surface their normals describe: at most 0.05 on the
  /// clean samples of the accuracy cases (0.012 for the dragon's 10^5 points), up to 0.20 on the
  /// vertices of the bundled low-poly meshes (cow.ply), 0.38 and 0.52 on the dragon with noise of
  /// 0.1 % and 0.5 % of its diagonal. 0 without normals or with fewer than 20 offsets.
  double tangent_offset = 0;
};
/// sampled_sparse_area and the tangent offset in one pass (the offset only with normals given).
/// Without `density` only the offset (sparse_area stays 0): the pass then looks only within the
/// offsets' radius of each sample, several times faster on a large cloud, the offset the same.
SampledSurface sample_surface(std::span<const Vec3f> positions, std::span<const Vec3f> normals, double spacing,
                              int threads, bool density = true);

}  // namespace pointvis::detail
