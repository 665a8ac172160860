// For benchmarks and accuracy runs only (issue 3): the harder clouds that `pointvis eval` (and so
// bench/accuracy/) and the accuracy tests make from a clean sample: noise, a non-uniform subset,
// outliers. Installed, but not included by pointvis.h: a user of the library does not need them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pointvis/point_cloud.h"
#include "pointvis/vec.h"

namespace pointvis {

/// Adds isotropic Gaussian noise, standard deviation `sigma` world units per coordinate, to every
/// position. Deterministic for `seed`: a counter-based hash of (seed, index) through Box-Muller, so
/// point i moves the same whatever the cloud's size.
/// Throws Error(bad_argument) for a negative or non-finite sigma.
void add_position_noise(std::span<Vec3f> positions, double sigma, std::uint64_t seed);

/// Indices (ascending) of a subset whose density differs 1 : 1/keep_fraction between halves: every
/// point with x below the bounding-box centre, and each other point with probability
/// `keep_fraction`, decided by a hash of (seed, index), so the choice does not depend on order.
/// Throws Error(bad_argument) for keep_fraction outside [0, 1].
std::vector<std::uint32_t> nonuniform_subset(std::span<const Vec3f> positions, double keep_fraction,
                                             std::uint64_t seed);

/// Appends round(fraction x size) outliers, as photogrammetry leaves them: points uniform in the
/// bounding box of the cloud as it was, each coordinate from a hash of (seed, index). Where the
/// cloud has normals the outliers get random unit normals, colours grey, extra attributes 0.
/// Returns how many were added. Throws Error(bad_argument) for a fraction outside [0, 1].
std::size_t add_outliers(PointCloud& cloud, double fraction, std::uint64_t seed);

/// The points at `indices`, every attribute (extra ones too) carried.
PointCloud select_points(const PointCloud& cloud, std::span<const std::uint32_t> indices);

}  // namespace pointvis
