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
/// about kSurfaceFitRadius x `noise` of it, its position along the surface kept. Empty when the
/// noise is within what the normal estimate's own neighbourhood (`k` points) averages out, or
/// either measure is not positive: the cloud is then used as it is. Points with a NaN or infinite
/// coordinate, or too few neighbours to fit, stay where they are.
std::vector<Vec3f> surface_positions(std::span<const Vec3f> positions, double noise, double spacing, std::size_t k,
                                     int threads);

}  // namespace pointvis::detail
