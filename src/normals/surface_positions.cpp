// A cloud whose noise spans several point spacings has a front layer as thick as the noise: the
// nearest of the points over a pixel lies about two deviations in front of the surface, the points
// of the surface up to two behind it, and at a silhouette the noisy points of the far side lie in
// front of the near side's. Visibility decided on such positions hides much of the front layer and
// shows the first points of the far side whatever the tolerance. Moving each point across the
// surface onto the surface its neighbours describe (a quadratic height field over their plane, so
// that curvature is kept) takes most of the noise out of the depth while keeping the point where
// it is along the surface, which is all a view's mask needs of it (the truth of a noisy scan is
// that of the surface it samples). The neighbourhood reaches about kSurfaceFitRadius deviations:
// the fit's error at the point falls with the points it takes (about noise x sqrt(6 / m) for m
// points and 6 terms), its bias grows with the detail it flattens. Where the radius holds more
// than kSurfaceFitPoints points, the fit runs on an even subsample (every s-th point in the grid's
// Morton order), one fit per subsample point, each point moved onto its nearest subsample point's,
// so that the cost per point is bounded whatever the density. The fit runs twice, the
// second time on the moved points, and hands back the normal of the second fit's plane. Where it holds no
// more points than the normal estimate's own neighbourhood, the noise is within what that
// neighbourhood and the tolerance's thickness term take in: the cloud is left as it is (every clean
// case of bench/accuracy, the fused and real scans among them). Measured in docs/accuracy.md
// (2026-12-23, fourth pass).
#include "normals/surface_positions.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "normals/height_field.h"
#include "normals/neighbour_grid.h"
#include "core/parallel_for.h"

namespace pointvis::detail {
namespace {

// Chosen on the training cases of bench/accuracy/manifest.json (docs/accuracy.md): 1.5, 2, 2.5 and 3
// deviations gave dragon-noise-0.01 0.8104, 0.8172, 0.8123, 0.8083 and dragon-noise-0.005-1m
// 0.8707, 0.8892, 0.8901, 0.8873.
constexpr double kSurfaceFitRadius = 2.0;
// A point farther off the fitted surface than this many deviations is not that surface's noise (an
// outlier over it, the far side of a thin part): it stays where it is. (No limit scored the same on
// dragon-noise-0.01: 0.8174 against 0.8172.)
constexpr double kMaxOffsetDeviations = 4;
// Fitted twice, the second time to the moved points: dragon-noise-0.005-1m 0.8892 -> 0.8993,
// dragon-noise-0.01 0.8172 -> 0.8173; three times dragon-noise-0.01 0.8104.
constexpr int kSurfacePasses = 2;
// A fit of 6 terms to m points leaves about noise x sqrt(6 / m) at the point: just above the gate
// (m near 16) barely less than the noise itself. So the fit takes at least kMinFitPoints points,
// reaching beyond 2 deviations where the noise is that low. Measured (docs/accuracy.md, 2026-12-23,
// fourth pass): fused-a (27 points within 2 deviations) 0.9692 -> 0.9723 (32: 0.9713); with the
// gate lowered to 8 points, fused-b 0.9635 -> 0.9814, real-rgbd 0.9297 -> 0.9820; the noisy sphere
// of the tests 0.9595 -> 0.9700; bunny-noise-0.005 (45) 0.9419 -> 0.9412; the other noise cases
// hold more.
constexpr std::size_t kMinFitPoints = 48;

// Where the fit runs on a subsample, a point takes the height field of its nearest subsample
// point rather than one fitted to its own nearest: the neighbourhoods of points closer than a
// subsample spacing are nearly the same, so one fit serves about `step` points and the pass needs
// one search of fit_points neighbours per subsample point, one of a single neighbour per point.
// Measured (docs/accuracy.md, 2026-12-24; 2 passes of 10^6 noisy dragon points, 2 threads): 3.98 ->
// 1.50 s, the noise cases' F1 within -0.0007 and +0.0016 of their own fits; each point the field
// of the subsample point its Morton order falls to instead (no search) lost up to 0.044
// (bunny-noise-0.01-1m), the Morton order's jumps putting points at the edge of a far fit.
// The single neighbour's grid has cells for kNearestCellNeighbours, whose lists are short
// (1, 2, 4, 8, 16: the two passes in 1.80-1.86, 1.56-1.62, 1.55, 1.46-1.49, 1.48-1.50 s).
constexpr std::size_t kNearestCellNeighbours = 8;

Vec3f to_vec3f(const Eigen::Vector3d& v) {
  return Vec3f{static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

// Point i of `out` moved onto `field` where it lies within kMaxOffsetDeviations of it.
void move_onto(const HeightField& field, double noise, std::size_t i, SurfaceFit& out) {
  const Eigen::Vector3d p = to_eigen(out.positions[i]);
  const double offset = field.offset(p);
  if (!(std::abs(offset) <= kMaxOffsetDeviations * noise)) return;
  out.positions[i] = to_vec3f(p - offset * field.normal);
  out.normals[i] = to_vec3f(field.normal);
}

// A height field fitted to the `fit_points` nearest of every point of `grid` (which holds
// `points`), on the threads, each handed to use(index of the point in `points`, field); none for a
// point with fewer than 10 neighbours.
template <class Use>
void fit_each(const NeighbourGrid& grid, std::span<const Vec3f> points, std::size_t fit_points, int threads,
              const Use& use) {
  parallel_ranges(grid.size(), threads, 1024, [&](std::size_t begin, std::size_t end) {
    NeighbourGrid::Scratch scratch;
    std::uint32_t idx[kSurfaceFitPoints];
    float d2[kSurfaceFitPoints];
    for (std::size_t j = begin; j < end; ++j) {
      const std::size_t f = grid.nearest(j, fit_points, idx, d2, scratch);
      if (f < 10) continue;
      HeightField field = neighbourhood_plane(points, idx, f);
      fit_heights(field, points, idx, f);
      use(grid.order()[j], field);
    }
  });
}

// One pass: every point moved onto the fit to the `fit_points` nearest of the subsample of every
// `step`-th point (all of them for 1): its own where step is 1, its nearest subsample point's else.
SurfaceFit fit_pass(std::span<const Vec3f> positions, double noise, double spacing, std::size_t step,
                    std::size_t fit_points, int threads) {
  // This grid's order sets the subsample; the subsample's own grids only answer queries, so their
  // cells follow their points (grid_for_neighbours: the points of a noisy cloud fill a shell).
  const NeighbourGrid grid(positions, cell_for_neighbours(spacing, fit_points), threads);
  const std::span<const std::uint32_t> order = grid.order();
  SurfaceFit out;
  out.positions.assign(positions.begin(), positions.end());
  out.normals.assign(positions.size(), Vec3f{});
  if (step == 1) {
    fit_each(grid, positions, fit_points, threads,
             [&](std::uint32_t i, const HeightField& field) { move_onto(field, noise, i, out); });
    return out;
  }
  std::vector<Vec3f> sample;
  sample.reserve(order.size() / step + 1);
  for (std::size_t j = 0; j < order.size(); j += step) sample.push_back(positions[order[j]]);
  if (sample.size() < 2 * fit_points) return {};
  const double sample_spacing = spacing * std::sqrt(static_cast<double>(step));
  const NeighbourGrid sample_grid = grid_for_neighbours(sample, sample_spacing, fit_points, threads);
  // The subsample's fields (none where too few neighbours to fit: the points taking it stay).
  std::vector<HeightField> fields(sample.size());
  std::vector<std::uint8_t> fitted(sample.size(), 0);
  fit_each(sample_grid, sample, fit_points, threads, [&](std::uint32_t m, const HeightField& field) {
    fields[m] = field;
    fitted[m] = 1;
  });
  const NeighbourGrid nearest_grid = grid_for_neighbours(sample, sample_spacing, kNearestCellNeighbours, threads);
  parallel_ranges(order.size(), threads, 1024, [&](std::size_t begin, std::size_t end) {
    NeighbourGrid::Scratch scratch;
    std::uint32_t m = 0;
    float d2 = 0;
    for (std::size_t j = begin; j < end; ++j) {
      const std::uint32_t i = order[j];
      if (nearest_grid.nearest_to(positions[i], 1, &m, &d2, scratch) == 1 && fitted[m]) move_onto(fields[m], noise, i, out);
    }
  });
  return out;
}

// Points within the fit's radius at the local density: NormalEstimate::spacing is the median
// nearest-neighbour distance of a random sample of density rho, sqrt(ln 2 / (pi rho)).
double points_within_fit(double noise, double spacing) {
  return std::log(2.0) * std::pow(kSurfaceFitRadius * noise / spacing, 2);
}

}  // namespace

bool surface_fit_applies(double noise, double spacing, std::size_t k) {
  return noise > 0 && spacing > 0 && points_within_fit(noise, spacing) > static_cast<double>(k);
}

SurfaceFit surface_positions(std::span<const Vec3f> positions, double noise, double spacing, std::size_t k,
                             int threads) {
  if (!surface_fit_applies(noise, spacing, k) || positions.empty()) return {};
  const double within = points_within_fit(noise, spacing);
  const std::size_t step = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(within / static_cast<double>(kSurfaceFitPoints))));
  const std::size_t fit_points = std::min(kSurfaceFitPoints, std::max(kMinFitPoints, static_cast<std::size_t>(std::llround(within))));
  SurfaceFit moved;
  for (int pass = 0; pass < kSurfacePasses; ++pass) {
    SurfaceFit next = fit_pass(pass == 0 ? positions : std::span<const Vec3f>(moved.positions), noise, spacing, step, fit_points, threads);
    if (next.positions.empty()) return {};
    moved = std::move(next);
  }
  moved.fit_points = fit_points;
  return moved;
}

}  // namespace pointvis::detail
