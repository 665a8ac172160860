// Internal: what surface mode measures of a cloud whose normals are given (given_cloud.cpp says
// why): a spacing per point where it is sampled unevenly, the estimate's measures where it is noisy.
// compute_visible_masks and the viewer's scene both take them from here.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "pointvis/normals.h"
#include "pointvis/vec.h"

namespace pointvis::detail {

struct GivenCloudMeasures {
  double sparse_area = 0;     ///< SampledSurface::sparse_area (0 when the density is not followed)
  double tangent_offset = 0;  ///< SampledSurface::tangent_offset, in spacings (0 when not measured)
  /// Unevenly sampled (and not noisy): each point's spacing (own_spacings); else empty.
  std::vector<float> spacings;
  /// Noisy: the cloud measured as one without normals is (estimate_cloud_normals with `estimate`):
  /// its thickness, spacings, positions moved onto the surface and neighbours; its normals are not
  /// used. Else null (and then `spacings` may hold the uneven density's).
  std::shared_ptr<const CloudNormals> noisy;
};

/// One sample pass (sample_surface) over `positions` at the cloud's `spacing`, then what it calls
/// for: where `follow_noise` and the tangent offset is above 0.3 spacings (given_cloud.cpp), the
/// estimate, kept where its surface fit moved the points onto the surface (noise wider than its
/// neighbourhoods average out); else the spacings per point where `follow_density` and the density
/// is uneven. `progress` hears the estimate's, `spacings_progress` the spacings' (0 of n points as
/// they start, n of n as they end; nothing where they are not worked out).
GivenCloudMeasures measure_given_cloud(std::span<const Vec3f> positions, std::span<const Vec3f> normals, double spacing,
                                       const VisibilityNormalsSettings& estimate, bool follow_density,
                                       bool follow_noise, int threads, const NormalProgress& progress = {},
                                       const NormalProgress& spacings_progress = {});

}  // namespace pointvis::detail
