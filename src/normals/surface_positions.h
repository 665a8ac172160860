// Internal: a noisy cloud's points moved onto the surface their neighbourhood describes, for the
// visibility passes (surface_positions.cpp says how and why).
#pragma once

#include <span>
#include <vector>

#include "pointvis/point_cloud.h"

namespace pointvis::detail {

/// How many of the nearest points the fit of surface_positions takes, at most.
inline constexpr std::size_t kSurfaceFitPoints = 64;

/// `positions` moved onto the surface of noise `noise` (a standard deviation across the surface,
/// world units) sampled at the local spacing `spacing` (NormalEstimate::spacing's measure): each
/// point along its neighbourhood's normal onto a quadratic height field fitted to the points within
/// about 2 x `noise` of it (48 at least, 64 at most), its position along the surface kept; twice, the second time on the
/// moved points. Empty (both vectors) when the noise is within what the normal estimate's own
/// neighbourhood (`k` points) averages out, or either measure is not positive: the cloud is then
/// used as it is. Points with a NaN or infinite coordinate, too few neighbours to fit, or farther
/// than 4 x `noise` off the fit stay where they are (normal zero).
struct SurfaceFit {
  std::vector<Vec3f> positions;
  /// Per point: the unit normal of the plane of its fit's neighbourhood (arbitrary sign), zero
  /// where the point was not fitted.
  std::vector<Vec3f> normals;
  /// The points each fit took: about the points within 2 x `noise` of a point, at least 48 and at
  /// most kSurfaceFitPoints.
  std::size_t fit_points = 0;
};
SurfaceFit surface_positions(std::span<const Vec3f> positions, double noise, double spacing, std::size_t k,
                             int threads);

/// Whether surface_positions moves a cloud of that noise and spacing, fitted with `k` points at
/// the finest scale: false where the noise is within what they average out (or either measure is
/// not positive), and surface_positions answers empty.
bool surface_fit_applies(double noise, double spacing, std::size_t k);

}  // namespace pointvis::detail
