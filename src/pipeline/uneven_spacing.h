// Internal: a spacing per point for a cloud with normals whose density varies (uneven_spacing.cpp
// says why and how).
#pragma once

#include <span>
#include <vector>

#include "pointvis/vec.h"

namespace pointvis::detail {

/// Where a part of the surface is sampled much more sparsely than the typical point
/// (sampled_sparse_area at least kUnevenSparseArea), each point's spacing from its k nearest
/// (NormalEstimate::spacing, one scale), held to [cloud_spacing, kMaxSpacingOverCloud (surface_rule.h) x
/// cloud_spacing]; else empty (the cloud's spacing serves every point). `sparse_area`, where
/// given, gets the sampled fraction.
std::vector<float> spacings_for_uneven_density(std::span<const Vec3f> positions, double cloud_spacing, int k,
                                               int threads, double* sparse_area = nullptr);

/// Whether a sampled sparse area (sampled_sparse_area) calls for a spacing per point.
bool density_is_uneven(double sparse_area);
/// The spacing per point spacings_for_uneven_density hands back where the density is uneven.
std::vector<float> own_spacings(std::span<const Vec3f> positions, double cloud_spacing, int k, int threads);

}  // namespace pointvis::detail
