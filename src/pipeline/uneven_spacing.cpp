// A spacing per point where a cloud with normals is sampled unevenly (uneven_spacing.h).
//
// Surface mode sizes each splat and tolerance from the point spacing. With the cloud's median
// spacing, a part sampled more sparsely than the rest (a scan's far range; photogrammetry where the
// texture is poor) gets splats too small to close its surface, and what lies behind shows through
// its gaps. A cloud without normals gets a spacing per point from its normal estimate
// (normals_for_visibility); one with normals had none. Measured with bench/accuracy/run.py (given
// normals, each point's spacing from its 16 nearest, docs/accuracy.md "Spacing per point on
// 2026-12-24"): bunny-nonuniform (one half 10x denser) 0.9409 -> 0.9732, but dragon-noise-0.005
// 0.8847 -> 0.8482 and teapot-outliers-0.01 0.9682 -> 0.9613: a noisy layer's points lie closer
// than its surface's spacing, and an outlier's neighbours far away. Held to [the cloud's spacing,
// 4 x it]: 0.9734, 0.8847 and 0.9686, the clean cases the same or up to +0.002. The estimate costs a
// k-nearest search over every point, so it runs only where the spacing estimate's sample finds a
// part of the surface (by area) much sparser than the typical point (density_spread.h).
#include "pipeline/uneven_spacing.h"

#include <algorithm>

#include "pointvis/normals.h"
#include "visibility/density_spread.h"
#include "visibility/surface_rule.h"

namespace pointvis::detail {
namespace {

// The sparse part of the surface that pays for the estimate. Measured (sampled_sparse_area) on the
// accuracy cases with normals: 0 on the evenly sampled ones (clean, noisy, the mesh's vertices,
// 10^4 to 10^6 points), 0.039 on teapot-outliers-0.01 (outliers near the surface, whose counts are
// partial), 0.41 on bunny-nonuniform.
constexpr double kUnevenSparseArea = 0.1;

}  // namespace

bool density_is_uneven(double sparse_area) { return sparse_area >= kUnevenSparseArea; }

std::vector<float> own_spacings(std::span<const Vec3f> positions, double cloud_spacing, int k, int threads) {
  NormalSettings s;
  s.k = k;
  s.scales = 1;
  s.orientation = NormalOrientation::none;
  s.threads = threads;
  std::vector<float> spacing = estimate_normals(positions, s).spacing;
  const auto lo = static_cast<float>(cloud_spacing), hi = static_cast<float>(kMaxSpacingOverCloud * cloud_spacing);
  for (float& x : spacing) x = std::clamp(x, lo, hi);  // a point without one (0) gets the cloud's
  return spacing;
}

}  // namespace pointvis::detail
