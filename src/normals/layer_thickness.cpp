#include "normals/layer_thickness.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "normals/height_field.h"
#include "core/parallel_for.h"

namespace pointvis::detail {
namespace {

// Layers of one surface farther apart than the finest neighbourhood reaches (a fused scan's frames
// out of register by a centimetre or two, a depth sensor's quantisation steps at range) leave each
// layer flat on its own, so the thickness of the k nearest is that of one layer, and the surface
// tolerance, 4 x that, falls short of the spread of the points a camera sees as one surface. At
// coarser scales the neighbourhoods take in the other layers: the subsamples of every 4th, 16th,
// ... point in the grid's Morton order, as the estimate's own scales (estimate_normals.cpp), each
// doubling the radius, up to kLayerScales (the estimate's own subsamples and grids where it has
// them, so only their queries are added). At each, the spread across the surface is measured with
// its curvature fitted away (a quadratic height field over the neighbourhood's plane), robustly
// (from the median squared residual, as a normal spread; outliers do not count), and only where
// the neighbourhood is still flat at that scale (kLayerFlatness, the estimate's kFlatEnough: across
// the plane at most 0.3 of its spread along it), so that neither creases nor thin parts nor
// detail reaching across the object count as layers. A point's thickness is the largest of its
// own and those of the nearest subsample points (the one its Morton order falls to: the noise of a
// scan varies slowly), then held to 3 x the cloud's median as before. Measured (docs/accuracy.md,
// 2026-12-23, third pass): real-rgbd 0.9698 -> 0.9828, bunny with 0.5 % noise 0.8584 -> 0.8671,
// the clean and the floor cases within 0.0003; 3 scales gave real-rgbd 0.9749, 5 let the floor's
// neighbourhoods take in the objects standing on it; without the flatness test the dragon fell
// from 0.953 to 0.756.
constexpr int kLayerScales = 4;
constexpr double kLayerFlatness = 0.3;
constexpr std::size_t kLayerNeighbours = 16;

// The spread across the surface of points `idx` (f of them), curvature fitted away; 0 where the
// neighbourhood is not flat enough or too small to fit.
double layer_spread(std::span<const Vec3f> pts, const std::uint32_t* idx, std::size_t f) {
  if (f < 10) return 0;
  HeightField field = neighbourhood_plane(pts, idx, f);
  const double l0 = std::max(0.0, field.smallest), l1 = field.middle;
  if (!(l1 > 0) || std::sqrt(l0 / l1) > kLayerFlatness) return 0;
  fit_heights(field, pts, idx, f);
  double squared[kLayerNeighbours];
  for (std::size_t j = 0; j < f; ++j) {
    const double r = field.offset(to_eigen(pts[idx[j]]));
    squared[j] = r * r;
  }
  std::nth_element(squared, squared + f / 2, squared + f);
  // The median of r^2 is 0.455 sigma^2 for a normal spread; f / (f - 6) for the 6 fitted terms.
  const double spread = std::sqrt(squared[f / 2] / 0.455 * static_cast<double>(f) / static_cast<double>(f - 6));
  return std::isfinite(spread) ? spread : 0;
}

}  // namespace

std::vector<float> widen_by_layers(std::span<const Vec3f> positions, std::span<const float> thickness,
                                   const NeighbourGrid& grid, double spacing,
                                   std::span<const std::vector<Vec3f>> scale_points,
                                   std::span<const NeighbourGrid> scale_grids, int threads) {
  std::vector<float> widened(thickness.begin(), thickness.end());
  const std::size_t k = kLayerNeighbours;
  if (!(spacing > 0)) return widened;
  const std::span<const std::uint32_t> order = grid.order();
  for (int level = 1; level <= kLayerScales; ++level) {
    const std::size_t step = std::size_t{1} << (2 * level);
    if (grid.size() / step < 4 * k) break;
    // The estimate's subsample and grid of this level, or ones built the same way.
    std::vector<Vec3f> own_sub;
    std::optional<NeighbourGrid> own_coarse;
    const auto s = static_cast<std::size_t>(level - 1);
    const bool given = s < scale_points.size() && s < scale_grids.size();
    if (!given) {
      own_sub.reserve(grid.size() / step + 1);
      for (std::size_t j = 0; j < grid.size(); j += step) own_sub.push_back(positions[order[j]]);
      own_coarse.emplace(own_sub, cell_for_neighbours(spacing * std::pow(2.0, level), k));
    }
    const std::span<const Vec3f> sub = given ? std::span<const Vec3f>(scale_points[s]) : std::span<const Vec3f>(own_sub);
    const NeighbourGrid& coarse = given ? scale_grids[s] : *own_coarse;
    std::vector<float> spread(sub.size(), 0.0f);
    // In the coarse grid's own order: consecutive queries share its blocks (the answers are each
    // point's own whatever the order).
    parallel_ranges(coarse.size(), threads, 1024, [&](std::size_t begin, std::size_t end) {
      NeighbourGrid::Scratch scratch;
      std::uint32_t idx[kLayerNeighbours];
      float d2[kLayerNeighbours];
      for (std::size_t j = begin; j < end; ++j) {
        const std::size_t f = coarse.nearest(j, k, idx, d2, scratch);
        spread[coarse.order()[j]] = static_cast<float>(layer_spread(sub, idx, f));
      }
    });
    for (std::size_t j = 0; j < grid.size(); ++j) widened[order[j]] = std::max(widened[order[j]], spread[j / step]);
  }
  return widened;
}

}  // namespace pointvis::detail
