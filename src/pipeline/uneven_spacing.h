// Internal: a spacing per point for a cloud with normals whose density varies (uneven_spacing.cpp
// says why and how).
#pragma once

#include <span>
#include <vector>

#include "pointvis/vec.h"

namespace pointvis::detail {

/// Whether a sampled sparse area (sampled_sparse_area, SampledSurface::sparse_area) calls for a
/// spacing per point: a part of the surface sampled much more sparsely than the typical point
/// (at least kUnevenSparseArea). measure_given_cloud (given_cloud.h) asks.
bool density_is_uneven(double sparse_area);
/// Each point's spacing from its k nearest (NormalEstimate::spacing, one scale), held to
/// [cloud_spacing, kMaxSpacingOverCloud (surface_rule.h) x cloud_spacing]: what a cloud whose
/// density is uneven gets.
std::vector<float> own_spacings(std::span<const Vec3f> positions, double cloud_spacing, int k, int threads);

}  // namespace pointvis::detail
