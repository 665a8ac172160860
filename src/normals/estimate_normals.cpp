// Normals by principal component analysis of each point's nearest neighbours (normals.h). The paper
// takes normals as given (section 2.2) and needs them for back points (2.4); scans have none.
#include "pointvis/normals.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "core/huge_pages.h"
#include "normals/layer_thickness.h"
#include "normals/normal_field.h"
#include "normals/neighbour_grid.h"
#include "pointvis/error.h"
#include "pointvis/point_cloud.h"
#include "pointvis/visibility.h"
#include "core/parallel_for.h"

namespace pointvis {
namespace {

// A neighbourhood whose spread across its main axis is below this fraction of the spread along it
// (ratio of standard deviations, squared for the eigenvalues) is a line: its plane is undefined.
constexpr double kLineEigenvalueRatio = 1e-8;  // (1e-4)^2
// A neighbourhood is taken as a plane, and no coarser scale is tried, when its spread across the
// fitted plane is below this fraction of its spread along the plane's second axis:
// sqrt(lambda0 / lambda1). A disk of radius r with noise sigma across it gives 2 sigma / r, so
// this asks for r above about 6 sigma, where the normal tilts by a few degrees at most; a blob
// of k = 16 points drawn from a ball (noise of many spacings) gives about 0.8, and below 0.3
// rarely. Clean samples are far flatter (a sphere of radius 10 spacings at k = 16: ~0.02).
constexpr double kFlatEnough = 0.3;
// A neighbourhood is a strip rather than a patch of surface when its spread along the plane's
// second axis is below this fraction of its spread along the first: sqrt(lambda1 / lambda2). On a
// LiDAR scan's floor the k nearest lie on one scan line (the lines are 10 times farther apart
// than the points along them), and the range noise, along the sensor's rays, spreads them across
// the line in the plane of the line and the rays: that plane is then fitted, flat enough by
// kFlatEnough's measure, with a normal edge-on to the sensor, tilted from the floor's by up to 90
// degrees. Such a neighbourhood tries the coarser scales too, and keeps the first one that is
// flat and not a strip. The k = 16 nearest of an even random sample of a plane fall below 0.36
// once in 1000, below 0.47 once in 100 (measured over 3000 neighbourhoods), so 0.3 leaves clean
// samples alone but along thin parts, whose coarser scales are seldom flat. Measured on the
// training cases (docs/accuracy.md, 2026-12-23 fifth pass): lidar-a 0.9292 -> 0.9340; 0.35 gave
// 0.9359 but cost cow-outliers-0.01 0.0002, 0.5 gave 0.9446 but cost the clean dragon 0.003.
constexpr double kStripElongation = 0.3;
// A flat neighbourhood that is no strip but less even than a disk (elongation below
// kScanLineSuspect) may still be one scan line: near a LiDAR sensor the points along a line lie
// closer than the range noise, which spreads them along the sensor's rays, so the k nearest form a
// flat sheet in the plane of the line and the rays, wide enough not to count as a strip (on
// lidar-b's floor: flatness 0.01, elongation 0.54, normal 69 degrees from the floor's; a quarter of
// its 247,000 floor points had normals more than 25 degrees off). Such a point tries up to
// kScanLineLevels coarser scales, and takes the first flat one that is no strip where its normal
// is more than 30 degrees (kScanLineCos) from the fine one's: a coarser neighbourhood spans
// several lines and fits the surface. On a clean surface the coarse normal agrees and the fine
// fit stays, so the coarse search is the cost: 0.54 -> 0.68 s for the normals of 10^6 points of
// the dragon (`pointvis normals --orient none`, 2 threads, medians of 5 alternating runs; in an
// earlier run against 0.61 s, every flat point tried took 0.94 s and below 0.6 only 0.67 s), the
// whole one-view `pointvis visible` without normals 1.38 -> 1.46 s. Measured on the 36 accuracy
// cases (docs/accuracy.md, "Scan lines on 2026-12-24"): floor normals off by more than 25 degrees
// 61,291 -> 4,777 of lidar-b's 247,299; lidar-a
// 0.9370 -> 0.9530, lidar-b 0.9342 -> 0.9556 (worst view 0.8182 -> 0.8512), every other case
// within 0.0001 (0.6: 0.9513 and 0.9525; every flat point: 0.9535 and 0.9567).
constexpr double kScanLineSuspect = 0.7;
constexpr double kScanLineCos = 0.866;
constexpr std::size_t kScanLineLevels = 2;
// A fine neighbourhood flatter than this (kFlatEnough's measure) lies on a surface whose noise is
// far below its radius: there the plane's error comes from the surface's own bend across the k
// nearest (a curved part, the facets of a mesh), not from noise, and the normal is refitted with
// the neighbours weighted by (1 - d^2 / r^2)^2, r the k-th distance (a biweight: no exp per
// neighbour), so that the nearest set it. Noisier neighbourhoods keep the even weights, which
// average the noise out. Measured against the face normals of 10^5 points of the cow: median error
// 2.43 -> 1.70 degrees (test CleanMeshSamplesFollowTheirOwnFacesWhereTheSurfaceBends). A probe
// over the 8 views of the accuracy cases counted in-view points whose normal, oriented at best,
// puts them on the wrong side of the camera: cow 20,031 -> 18,236, dragon 23,920 -> 22,142, the
// bunny with noise of 0.1 % of the diagonal 26,474 -> 26,483 (none of its points is this flat).
// Sharper weights gained more there (exp(-8 d^2 / r^2): 17,055 on the cow) but tilted a normal of
// a plane with noise of 1/30 of its spacing past 8 degrees (NoiseOfOneThousandthTiltsFewNormals-
// PastFiveDegrees); so did (1 - d^2 / r^2)^3; refitting every neighbourhood flatter than 0.3 cost
// the noisy bunny 2,500.
// On a LiDAR scan's floor the nearest few lie along one scan line: weighted, they are a strip whose
// plane turns about the line. A refit less even than kNearestElongation (kStripElongation's
// measure) keeps the even fit: without that limit (exp(-8 d^2 / r^2)), lidar-b lost 0.0018 of mean
// F1, its lowest view 0.0071; with it, 0.0002. On the 36 accuracy cases (docs/accuracy.md,
// "2026-12-25: every case beside Open3D's HPR, and the nearest neighbours' plane"):
// cow-no-normals 0.9648 -> 0.9668, dragon-no-normals
// 0.9622 -> 0.9634, cow-outliers-0.01 0.9602 -> 0.9620, lidar-a and lidar-b -0.0002, the clouds
// with normals unchanged.
constexpr double kNearestFlatness = 0.15;
constexpr double kNearestElongation = 0.5;
// A bend tilts the even plane by a few degrees; a refit that turns the normal by more than 10
// degrees has found another plane among the nearest: on real depth frames, a step of the sensor's
// depth quantisation, which the nearest few share. The real RGB-D test case
// (EvalAccuracyRegression.RealRgbdFramesScoredAgainstTheirOwnDepth) fell from 0.9894 to 0.9662
// without this limit, and with 14 degrees; with 5 or 10 it keeps 0.9894.
constexpr double kNearestTurnCos = 0.985;  // cos 10 degrees
// Each coarser scale keeps one point in kScaleStep of the one below (every kScaleStep-th in the
// grid's Morton order, so the subsample is spread evenly), which doubles the neighbourhood's radius.
constexpr std::size_t kScaleStep = 4;
// The runs of consecutive points (in the grid's order) of estimate_normal_field's sample.
constexpr std::size_t kSampleRun = 32;
// Points per unit of work handed to a thread, and per progress report.
constexpr std::size_t kPointsPerChunk = 4096;

void check_settings(const NormalSettings& s) {
  if (s.k < kMinNormalNeighbours || s.k > kMaxNormalNeighbours)
    throw_bad_argument("normal estimation: k = " + std::to_string(s.k) + "; expected a neighbour count in [" +
                       std::to_string(kMinNormalNeighbours) + ", " + std::to_string(kMaxNormalNeighbours) + "]");
  if (!std::isfinite(s.radius) || s.radius < 0)
    throw_bad_argument("normal estimation: radius = " + std::to_string(s.radius) +
                       "; expected 0 (k nearest only) or a positive finite distance");
  if (s.threads < 0 || s.threads > kMaxNormalThreads)
    throw_bad_argument("normal estimation: threads = " + std::to_string(s.threads) + "; expected 0 (all cores) to " +
                       std::to_string(kMaxNormalThreads));
  if (s.scales < 1 || s.scales > kMaxNormalScales)
    throw_bad_argument("normal estimation: scales = " + std::to_string(s.scales) + "; expected 1 to " +
                       std::to_string(kMaxNormalScales));
  if (s.orientation == NormalOrientation::toward_viewpoint && !is_finite(s.viewpoint))
    throw_bad_argument("normal estimation: the viewpoint has a NaN or infinite coordinate; expected a finite position");
}

// The sign rule of one NormalOrientation, and the direction a degenerate point's normal takes.
struct Orienter {
  NormalOrientation mode = NormalOrientation::none;
  Vec3d reference;  // viewpoint, or box centre

  Vec3d preferred_direction(Vec3d p) const {
    switch (mode) {
      case NormalOrientation::toward_viewpoint: return reference - p;
      case NormalOrientation::away_from_center: return p - reference;
      case NormalOrientation::consistent_outward:  // mapped to away_from_center by make_orienter
      case NormalOrientation::none: break;
    }
    return {0, 0, 1};
  }
};

Vec3d finite_box_center(std::span<const Vec3f> positions) {
  Vec3d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
           std::numeric_limits<double>::infinity()};
  Vec3d hi = -lo;
  for (const Vec3f& q : positions) {
    if (!is_finite(q)) continue;
    const Vec3d p = to_double(q);
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  return is_finite(lo) ? 0.5 * (lo + hi) : Vec3d{};
}

// consistent_outward starts from the per-point away_from_center rule, which also gives its
// degenerate points their direction; the propagation then decides the signs.
Orienter make_orienter(std::span<const Vec3f> positions, const NormalSettings& s) {
  Orienter o;
  o.mode = s.orientation == NormalOrientation::consistent_outward ? NormalOrientation::away_from_center : s.orientation;
  if (o.mode == NormalOrientation::toward_viewpoint) o.reference = s.viewpoint;
  if (o.mode == NormalOrientation::away_from_center) o.reference = finite_box_center(positions);
  return o;
}

// ---- the 3x3 symmetric eigenproblem, in closed form ---------------------------------------------

struct Eigen3 {
  double values[3];  // ascending
  Vec3d smallest;    // unit eigenvector of values[0]
  Vec3d largest;     // unit eigenvector of values[2], where asked for (solve_symmetric)
  bool ok = false;
};

// The eigenvector of eigenvalue `lambda`: the longest cross product of two rows of A - lambda I
// (each row is orthogonal to it). Accurate when lambda is apart from the other two eigenvalues,
// the only case whose answer is well defined.
Vec3d eigenvector(const double a[3][3], double lambda) {
  const Vec3d r0{a[0][0] - lambda, a[0][1], a[0][2]}, r1{a[1][0], a[1][1] - lambda, a[1][2]},
      r2{a[2][0], a[2][1], a[2][2] - lambda};
  const Vec3d c[3] = {cross(r0, r1), cross(r0, r2), cross(r1, r2)};
  const double l[3] = {dot(c[0], c[0]), dot(c[1], c[1]), dot(c[2], c[2])};
  const int best = l[0] >= l[1] ? (l[0] >= l[2] ? 0 : 2) : (l[1] >= l[2] ? 1 : 2);
  return l[best] > 0 ? c[best] * (1 / std::sqrt(l[best])) : Vec3d{};
}

// Eigenvalues by the trigonometric solution of the characteristic cubic (Smith, "Eigenvalues of
// a symmetric 3x3 matrix", CACM 1961), in double on a matrix scaled to unit size, so the small
// eigenvalue of a flat neighbourhood keeps an absolute error of ~1e-16 of the largest: its
// eigenvector (the normal) is then accurate to about that, far below any noise.
// `with_largest`: also the eigenvector of the largest eigenvalue (only a line's fit needs it).
Eigen3 solve_symmetric(const double m[3][3], bool with_largest) {
  Eigen3 e;
  double scale = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) scale = std::max(scale, std::abs(m[i][j]));
  if (!(scale > 0) || !std::isfinite(scale)) return e;
  double a[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[i][j] = m[i][j] / scale;
  const double q = (a[0][0] + a[1][1] + a[2][2]) / 3;
  const double p1 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
  const double p2 = (a[0][0] - q) * (a[0][0] - q) + (a[1][1] - q) * (a[1][1] - q) + (a[2][2] - q) * (a[2][2] - q) + 2 * p1;
  if (!(p2 > 0)) return e;  // a multiple of the identity: no direction stands out
  const double p = std::sqrt(p2 / 6);
  double b[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) b[i][j] = (a[i][j] - (i == j ? q : 0)) / p;
  const double det = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1]) - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0]) +
                     b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
  const double phi = std::acos(std::clamp(det / 2, -1.0, 1.0)) / 3;
  // Both from cos, not the second by the angle-sum identity from the first: that rounds the
  // smallest eigenvalue of a flat floor differently, and moved two floor cases' mean F1 by
  // -0.0003 and -0.0002 (a probe, 2026-12-25) for no time measurable.
  const double largest = q + 2 * p * std::cos(phi);
  const double smallest = q + 2 * p * std::cos(phi + 2 * std::numbers::pi / 3);
  const double middle = 3 * q - largest - smallest;
  e.values[0] = smallest * scale;
  e.values[1] = middle * scale;
  e.values[2] = largest * scale;
  e.smallest = eigenvector(a, smallest);
  if (with_largest) e.largest = eigenvector(a, largest);
  e.ok = e.smallest != Vec3d{};
  return e;
}

// ---- one neighbourhood --------------------------------------------------------------------------

struct Fit {
  Vec3d normal;        // unit, unoriented
  Vec3d along;         // the main axis (for neighbourhoods on a line)
  double flatness = 1; // sqrt(lambda0 / lambda1): 0 for a plane, about 1 for a ball
  double thickness = 0;
  double spacing = 0;  // local spacing: median nearest-neighbour distance of an even sample this dense
  bool plane = false;  // a plane is defined (at least 3 neighbours, not on one spot)
  bool line = false;
  double elongation = 1;  // sqrt(lambda1 / lambda2): 0 for a line, about 0.77 for an even disk
};

// The covariance of points[0..found) about their mean, each weighted by weight_of(j) >= 0 (not
// all 0; they need not sum to 1), in double: positions far from the origin lose nothing in the
// differences, and float sums of squares would. With weights of 1 it is the plain sums, bit for bit.
template <class WeightOf>
void weighted_covariance(const Vec3f* points, std::size_t found, const WeightOf& weight_of, double c[3][3]) {
  double total = 0;
  Vec3d mean;
  for (std::size_t j = 0; j < found; ++j) {
    const double w = weight_of(j);
    total += w;
    mean = mean + w * to_double(points[j]);
  }
  mean = mean * (1.0 / total);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) c[a][b] = 0;
  for (std::size_t j = 0; j < found; ++j) {
    const Vec3d d = to_double(points[j]) - mean;
    const double w = weight_of(j);
    c[0][0] += w * d.x * d.x;
    c[0][1] += w * d.x * d.y;
    c[0][2] += w * d.x * d.z;
    c[1][1] += w * d.y * d.y;
    c[1][2] += w * d.y * d.z;
    c[2][2] += w * d.z * d.z;
  }
  c[1][0] = c[0][1];
  c[2][0] = c[0][2];
  c[2][1] = c[1][2];
}

// The plane of the `found` points, evenly weighted. `squared_radius`: the squared distance to the
// farthest of them; `represented`: how many points of the cloud each stands for (1, or the
// subsample's step).
Fit fit_plane(const Vec3f* points, std::size_t found, double squared_radius, double represented) {
  Fit f;
  // found points (about found - 1/2 of them inside the radius) on pi r^2 of surface: a random
  // sample that dense has a median nearest-neighbour distance of 0.47 / sqrt(density).
  if (found >= 2 && squared_radius > 0)
    f.spacing = 0.47 * std::sqrt(std::numbers::pi * squared_radius / ((static_cast<double>(found) - 0.5) * represented));
  if (found < 3) return f;
  double c[3][3];
  weighted_covariance(points, found, [](std::size_t) { return 1.0; }, c);
  const Eigen3 e = solve_symmetric(c, false);
  if (!e.ok || !(e.values[2] > 0)) return f;  // all on one spot
  f.plane = true;
  f.normal = e.smallest;
  const double l0 = std::max(0.0, e.values[0]), l1 = std::max(0.0, e.values[1]);
  f.flatness = l1 > 0 ? std::sqrt(l0 / l1) : 1;
  f.thickness = std::sqrt(l0 / static_cast<double>(found));
  f.line = e.values[1] <= kLineEigenvalueRatio * e.values[2];
  if (f.line) f.along = solve_symmetric(c, true).largest;
  f.elongation = std::sqrt(l1 / e.values[2]);
  return f;
}

// The normal of the plane through `points` (ascending by their squared distances from the query,
// the last the farthest, at squared distance r^2) with each weighted by (1 - d^2 / r^2)^2; zero
// where it is undefined or a strip. See kNearestFlatness.
Vec3d nearest_weighted_normal(const Vec3f* points, const float* squared_distances, std::size_t found) {
  if (found < 3 || !(squared_distances[found - 1] > 0)) return {};
  const double inverse = 1 / static_cast<double>(squared_distances[found - 1]);
  double c[3][3];
  // The query itself is the first, at distance 0, so the weights never all vanish.
  weighted_covariance(points, found, [&](std::size_t j) {
    const double u = 1 - static_cast<double>(squared_distances[j]) * inverse;
    return u * u;
  }, c);
  const Eigen3 e = solve_symmetric(c, false);
  // A weighted neighbourhood on a line or a spot (the nearest few in a row) gives no plane.
  if (!e.ok || !(e.values[1] > kLineEigenvalueRatio * e.values[2])) return {};
  if (std::sqrt(std::max(0.0, e.values[1]) / e.values[2]) < kNearestElongation) return {};
  return e.smallest;
}

// ---- consistent_outward -----------------------------------------------------------------------------

// Hoppe, DeRose, Duchamp, McDonald, Stuetzle, "Surface reconstruction from unorganized points"
// (SIGGRAPH 1992), section 3.3: orient along a maximum spanning tree of the neighbour graph with
// weight |n_i . n_j|, so that the sign crosses between nearly parallel normals first and reaches
// creases and thin parts last. Built here by Kruskal's algorithm (edges sorted once, a union-find
// that keeps each point's sign relative to its root) rather than Prim's priority queue: the same
// tree up to ties, at a fraction of the cost. Ties go to the lower edge index, so the result is
// fixed. Hoppe roots the tree at the point of largest z with its normal up; we instead turn each
// piece as a whole so that most of its normals face away from the box centre, a vote that one
// stray top point cannot lose.
void orient_consistently(std::span<const Vec3f> positions, std::span<Vec3f> normals,
                         std::span<const std::uint32_t> graph, Vec3d center, std::vector<std::uint32_t>& piece_of,
                         int threads) {
  const std::size_t n = positions.size();
  detail::PieceSigns pieces = detail::propagate_signs(normals, graph, {}, threads);
  std::vector<std::int64_t> votes(pieces.count, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_finite(positions[i])) continue;
    const Vec3f normal = pieces.flip[i] ? -normals[i] : normals[i];
    const double facing = dot(to_double(normal), to_double(positions[i]) - center);
    votes[pieces.piece[i]] += facing > 0 ? 1 : (facing < 0 ? -1 : 0);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const bool flip = pieces.flip[i] != (votes[pieces.piece[i]] < 0);
    if (flip) normals[i] = -normals[i];
  }
  piece_of = std::move(pieces.piece);
}

// estimate_normal_field's fits, its graph and neighbour lists and its layers, before the
// orientation: on grids freed when it returns, so that the orientation's arrays can take their
// pages (about 35 MB for 10^6 points). `stopped` tells whether want.go_on_after_sample stopped it
// at its sample. n > 0.
detail::NormalField fitted_field(std::span<const Vec3f> positions, const NormalSettings& settings,
                                 const NormalProgress& progress, const detail::FieldRequest& want, const Orienter& orienter,
                                 bool& stopped) {
  using detail::kGraphDegree, detail::kNoNeighbour, detail::sample_step;
  detail::NormalField field;
  NormalEstimate& estimate = field.estimate;
  const std::size_t n = positions.size();
  detail::assign_huge(estimate.normals, n, Vec3f{});
  detail::assign_huge(estimate.thickness, n, 0.0f);
  detail::assign_huge(estimate.spacing, n, 0.0f);

  // The grid's cells from the median nearest-neighbour spacing of a sample (cell_for_neighbours):
  // its order (the Morton order of those cells) sets the coarser scales' subsamples below, so it
  // stays the same whatever the cloud. The coarser scales' own grids only answer queries, so their
  // cells follow their points (grid_for_neighbours). Measured on 10^6 points with noise of 0.5 % of
  // the diagonal (one thread, unoriented): 15.0 s of CPU with the surface rule's cells for every
  // grid, 7.5 s with the coarser scales' cells following their points; the same for the finest
  // grid too (a second grid for its queries, its order kept) saved nothing more.
  std::vector<Vec3f> finite_copy;
  std::span<const Vec3f> finite_positions = positions;
  for (const Vec3f& p : positions)
    if (!is_finite(p)) ++estimate.without_position;
  if (estimate.without_position > 0) {
    finite_copy.reserve(n - estimate.without_position);
    for (const Vec3f& p : positions)
      if (is_finite(p)) finite_copy.push_back(p);
    finite_positions = finite_copy;
  }
  const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(settings.k), n - estimate.without_position);
  const double spacing = estimate_point_spacing(finite_positions, kSpacingSamples, kSpacingSeed, settings.threads);
  const int threads = resolved_threads(settings.threads);
  const detail::NeighbourGrid grid(positions, detail::cell_for_neighbours(spacing, k), threads);
  finite_copy = {};

  // Coarser scales: every kScaleStep^s-th point of the grid's order, for neighbourhoods where the
  // finest one is not flat (noise of several spacings makes it a blob).
  const int scales = settings.radius > 0 ? 1 : settings.scales;
  std::vector<std::vector<Vec3f>> scale_points;
  std::vector<detail::NeighbourGrid> scale_grids;
  for (int s = 1; s < scales; ++s) {
    const std::size_t step = static_cast<std::size_t>(std::pow(kScaleStep, s));
    if (grid.size() / step < 4 * k) break;
    std::vector<Vec3f> sub;
    sub.reserve(grid.size() / step + 1);
    for (std::size_t j = 0; j < grid.size(); j += step) sub.push_back(positions[grid.order()[j]]);
    scale_points.push_back(std::move(sub));
  }
  for (std::size_t s = 0; s < scale_points.size(); ++s)
    scale_grids.push_back(
        detail::grid_for_neighbours(scale_points[s], spacing * std::pow(2.0, static_cast<double>(s + 1)), k, threads));

  const double squared_radius = settings.radius * settings.radius;
  // The orientation walks the neighbour graph: kept from the estimate's own queries.
  const bool keep_graph = want.graph || settings.orientation == NormalOrientation::consistent_outward;
  if (keep_graph) detail::assign_huge(field.graph, n * kGraphDegree, kNoNeighbour);
  // The neighbour lists asked for come from the fit's own query, made that long: the k nearest
  // are the first k of them (both lists are the brute-force order). Measured on the 10^6 noisy
  // dragon points moved onto their surface (estimate_cloud_normals, 2 threads): the 32 nearest from
  // a search of their own took 2.2 s; from the fit's query, the estimate took about 0.7 s more
  // (1.8 s against 1.15 s).
  const std::size_t keep = want.neighbours;
  const std::size_t query = std::max(k, keep);
  if (keep > 0) detail::assign_huge(field.neighbours, n * keep);

  struct Scratch {
    detail::NeighbourGrid::Scratch grid;
    std::vector<detail::NeighbourGrid::Scratch> scales;
    std::vector<std::uint32_t> indices;
    std::vector<float> squared_distances;
    std::vector<Vec3f> points;  // the neighbours' positions, from the grid (no gather from the cloud)
  };
  std::atomic<std::size_t> degenerate{0};
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  const std::size_t total = grid.size();

  // Each point's normal depends only on the grids and the point, and is written to its own slot,
  // so how chunks fall to threads, and which points are fitted first, changes nothing in the result.
  // Fits the j-th point of the grid's order; returns whether it is degenerate.
  const auto fit_point = [&](std::size_t j, Scratch& s) {
    const std::uint32_t i = grid.order()[j];
    // positions[i] from the grid's copy in its order: the cloud's array is in file order, where
    // each point's load was a cache miss (a sixth of the fit's time in a profile).
    const Vec3f here = grid.position(j);
    const std::size_t got = grid.nearest(j, query, s.indices.data(), s.squared_distances.data(), s.grid, s.points.data());
    for (std::size_t m = 0; m < keep; ++m) field.neighbours[i * keep + m] = m < got ? s.indices[m] : i;
    std::size_t found = std::min(got, k);
    if (squared_radius > 0) {
      // Ascending by distance: those within the radius come first.
      while (found > 0 && static_cast<double>(s.squared_distances[found - 1]) > squared_radius) --found;
    }
    if (keep_graph) {
      // The nearest ones come first, so the graph row holds the kGraphDegree nearest.
      std::size_t stored = 0;
      for (std::size_t m = 0; m < found && stored < kGraphDegree; ++m)
        if (s.indices[m] != i) field.graph[i * kGraphDegree + stored++] = s.indices[m];
    }
    Fit fit = fit_plane(s.points.data(), found,
                        found > 0 ? static_cast<double>(s.squared_distances[found - 1]) : 0.0, 1.0);
    // Before the coarser scales' queries take the scratch: the refit of a fine fit that stays.
    const Vec3d nearest = fit.plane && !fit.line && fit.flatness <= kNearestFlatness
                              ? nearest_weighted_normal(s.points.data(), s.squared_distances.data(), found)
                              : Vec3d{};
    bool fine = true;
    // A flat strip (a scan line) keeps its fit unless a coarser scale is flat and no strip; a
    // neighbourhood that is not flat keeps the flattest scale, as before.
    const bool flat_strip = fit.flatness <= kFlatEnough && fit.elongation < kStripElongation;
    if (fit.plane && !fit.line && (fit.flatness > kFlatEnough || flat_strip)) {
      for (std::size_t level = 0; level < scale_grids.size(); ++level) {
        const std::size_t f = scale_grids[level].nearest_to(here, k, s.indices.data(),
                                                            s.squared_distances.data(), s.scales[level],
                                                            s.points.data());
        const Fit coarse = fit_plane(s.points.data(), f,
                                     f > 0 ? static_cast<double>(s.squared_distances[f - 1]) : 0.0,
                                     std::pow(static_cast<double>(kScaleStep), static_cast<double>(level + 1)));
        if (flat_strip) {
          if (coarse.plane && !coarse.line && coarse.flatness <= kFlatEnough &&
              coarse.elongation >= kStripElongation) {
            fit = coarse;
            fine = false;
            break;
          }
          continue;
        }
        if (coarse.plane && !coarse.line && coarse.flatness < fit.flatness) {
          fit = coarse;
          fine = false;
        }
        if (fit.flatness <= kFlatEnough) break;
      }
    }
    if (fit.plane && !fit.line && fit.flatness <= kFlatEnough && !flat_strip && fit.elongation < kScanLineSuspect) {
      for (std::size_t level = 0; level < std::min(kScanLineLevels, scale_grids.size()); ++level) {
        const std::size_t f = scale_grids[level].nearest_to(here, k, s.indices.data(), s.squared_distances.data(),
                                                            s.scales[level], s.points.data());
        const Fit coarse = fit_plane(s.points.data(), f, f > 0 ? static_cast<double>(s.squared_distances[f - 1]) : 0.0,
                                     std::pow(static_cast<double>(kScaleStep), static_cast<double>(level + 1)));
        if (!coarse.plane || coarse.line || coarse.flatness > kFlatEnough || coarse.elongation < kStripElongation) continue;
        if (std::abs(dot(coarse.normal, fit.normal)) < kScanLineCos) {
          fit = coarse;
          fine = false;
        }
        break;
      }
    }
    if (fine && nearest != Vec3d{} && std::abs(dot(nearest, fit.normal)) >= kNearestTurnCos) fit.normal = nearest;
    const Vec3d position = to_double(here);
    Vec3d preferred = normalize(orienter.preferred_direction(position));
    if (preferred == Vec3d{}) preferred = {0, 0, 1};
    Vec3d normal = preferred;
    bool is_degenerate = !fit.plane || fit.line;
    if (fit.plane) {
      normal = fit.normal;
      if (fit.line) {
        // Any direction across the line fits; take the preferred one, made perpendicular to it.
        const Vec3d across = preferred - dot(preferred, fit.along) * fit.along;
        if (length(across) > 1e-6) normal = across;
      }
      if (orienter.mode != NormalOrientation::none && dot(normal, preferred) < 0) normal = -normal;
    }
    estimate.normals[i] = to_float(normalize(normal));
    estimate.thickness[i] = static_cast<float>(fit.thickness);
    estimate.spacing[i] = static_cast<float>(fit.spacing);
    return is_degenerate;
  };
  // Fits the points index_of(0), ..., index_of(count - 1) of the grid's order on the threads.
  const auto fit_points = [&](std::size_t count, const auto& index_of) {
    parallel_ranges(count, threads, kPointsPerChunk, [&](std::size_t begin, std::size_t end) {
      Scratch s;
      s.scales.resize(scale_grids.size());
      s.indices.resize(query);
      s.squared_distances.resize(query);
      s.points.resize(query);
      std::size_t local_degenerate = 0;
      for (std::size_t chunk = begin; chunk < end; chunk += kPointsPerChunk) {
        const std::size_t chunk_end = std::min(end, chunk + kPointsPerChunk);
        for (std::size_t t = chunk; t < chunk_end; ++t) local_degenerate += fit_point(index_of(t), s) ? 1 : 0;
        if (progress) {
          // Counted under the lock, so the reports arrive in increasing order whichever thread
          // finishes first.
          const std::lock_guard lock(progress_mutex);
          const std::size_t now = done += chunk_end - chunk;
          progress(now, total);
        }
      }
      degenerate += local_degenerate;
    });
  };
  // The sample first where it is asked for, then the others: runs of kSampleRun consecutive points
  // of the grid's order, one run in every `step` (so that each query but a run's first starts
  // from the previous one's neighbours, as in the one pass without a sample).
  const std::size_t step = want.go_on_after_sample ? sample_step(total) : 1;
  const std::size_t period = kSampleRun * step;
  const std::size_t sampled = total / period * kSampleRun + std::min(total % period, kSampleRun);
  fit_points(sampled, [&](std::size_t t) { return t / kSampleRun * period + t % kSampleRun; });
  estimate.degenerate = degenerate;
  if (want.go_on_after_sample && !want.go_on_after_sample(estimate)) {
    field.graph = {};
    field.neighbours = {};
    stopped = true;
    return field;
  }
  if (step > 1) {
    const std::size_t rest = period - kSampleRun;
    fit_points(total - sampled, [&](std::size_t t) { return t / rest * period + kSampleRun + t % rest; });
  }
  estimate.degenerate = degenerate;
  if (keep > 0 && estimate.without_position > 0)
    for (std::size_t i = 0; i < n; ++i)
      if (!is_finite(positions[i]))
        for (std::size_t m = 0; m < keep; ++m) field.neighbours[i * keep + m] = static_cast<std::uint32_t>(i);
  if (want.layers)
    field.layer_thickness = detail::widen_by_layers(positions, estimate.thickness, grid, spacing, scale_points, scale_grids,
                                                    threads);
  return field;
}

}  // namespace

namespace detail {

NormalField estimate_normal_field(std::span<const Vec3f> positions, const NormalSettings& settings,
                                  const NormalProgress& progress, const FieldRequest& want) {
  check_settings(settings);
  if (positions.size() >= std::numeric_limits<std::uint32_t>::max())
    throw_bad_argument("normal estimation: " + std::to_string(positions.size()) +
                       " points; at most 4294967294 are supported (32-bit indices)");
  if (positions.empty()) return {};
  const Orienter orienter = make_orienter(positions, settings);
  bool stopped = false;
  NormalField field = fitted_field(positions, settings, progress, want, orienter, stopped);
  if (stopped) return field;
  if (settings.orientation == NormalOrientation::consistent_outward)
    orient_consistently(positions, field.estimate.normals, field.graph, orienter.reference, field.estimate.piece,
                        resolved_threads(settings.threads));
  if (!want.graph) field.graph = {};
  return field;
}

}  // namespace detail

NormalEstimate estimate_normals(std::span<const Vec3f> positions, const NormalSettings& settings,
                                const NormalProgress& progress) {
  return std::move(detail::estimate_normal_field(positions, settings, progress, {}).estimate);
}

namespace {

// Flips every normal with dot(n, direction(p)) < 0, in double; returns how many it flipped.
template <class Direction>
std::size_t flip_against(const char* name, std::span<const Vec3f> positions, std::span<Vec3f> normals,
                         const Direction& direction) {
  if (positions.size() != normals.size())
    throw_bad_argument(std::string(name) + ": " + std::to_string(positions.size()) + " positions and " +
                       std::to_string(normals.size()) + " normals; expected one normal per position");
  std::size_t flipped = 0;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    if (dot(to_double(normals[i]), direction(to_double(positions[i]))) < 0) {
      normals[i] = -normals[i];
      ++flipped;
    }
  }
  return flipped;
}

}  // namespace

std::size_t orient_normals_toward(std::span<const Vec3f> positions, std::span<Vec3f> normals, Vec3d viewpoint) {
  return flip_against("orient_normals_toward", positions, normals, [&](Vec3d p) { return viewpoint - p; });
}

std::size_t orient_normals_away_from(std::span<const Vec3f> positions, std::span<Vec3f> normals, Vec3d center) {
  return flip_against("orient_normals_away_from", positions, normals, [&](Vec3d p) { return p - center; });
}

}  // namespace pointvis
