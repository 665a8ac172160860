// estimate_normals against analytic normals of sampled planes, spheres, cylinders and a torus;
// orientation (per point and propagated), thread-count independence, noise, degenerate
// neighbourhoods, argument checks and the `pointvis normals` command.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/normals.h"
#include "pointvis/sample.h"
#include "test_support.h"

namespace pointvis {
namespace {

// Own generator and distributions, so the samples are the same with every standard library.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double gaussian() {  // Box-Muller
    const double u1 = 1.0 - uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
};

/// Points and the analytic unit normal of the surface at each (outward for closed surfaces).
struct Samples {
  std::vector<Vec3f> positions;
  std::vector<Vec3d> normals;
};

constexpr Vec3d kPlaneOrigin{0.3, -0.2, 0.5};

/// Uniform on the square [-1, 1]^2 of the plane through kPlaneOrigin with normal (1, 2, 3)/|.|,
/// tilted so that no coordinate axis is special.
Samples tilted_plane(std::size_t n, std::uint64_t seed) {
  const Vec3d normal = normalize(Vec3d{1, 2, 3});
  const Vec3d e1 = normalize(cross(normal, Vec3d{1, 0, 0}));
  const Vec3d e2 = cross(normal, e1);
  SplitMix64 rng{seed};
  Samples s;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = 2 * rng.uniform() - 1, v = 2 * rng.uniform() - 1;
    s.positions.push_back(to_float(kPlaneOrigin + u * e1 + v * e2));
    s.normals.push_back(normal);
  }
  return s;
}

/// Uniform on the unit sphere around the origin (Archimedes: z uniform, longitude uniform).
Samples unit_sphere(std::size_t n, std::uint64_t seed) {
  SplitMix64 rng{seed};
  Samples s;
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 2 * rng.uniform() - 1, phi = 2 * std::numbers::pi * rng.uniform();
    const double rho = std::sqrt(std::max(0.0, 1 - z * z));
    const Vec3d u{rho * std::cos(phi), rho * std::sin(phi), z};
    s.positions.push_back(to_float(u));
    s.normals.push_back(u);
  }
  return s;
}

/// Uniform on the side of the cylinder of radius 1 around the z axis, z in [-1, 1] (no caps).
Samples unit_cylinder(std::size_t n, std::uint64_t seed) {
  SplitMix64 rng{seed};
  Samples s;
  for (std::size_t i = 0; i < n; ++i) {
    const double phi = 2 * std::numbers::pi * rng.uniform(), z = 2 * rng.uniform() - 1;
    const Vec3d u{std::cos(phi), std::sin(phi), 0};
    s.positions.push_back(to_float(Vec3d{u.x, u.y, z}));
    s.normals.push_back(u);
  }
  return s;
}

/// Uniform on the torus around the z axis with radii `ring` (centre to tube centre) and `tube`,
/// outward normals. Rejection sampling: the area element grows with the distance from the axis.
Samples torus(std::size_t n, double ring, double tube, std::uint64_t seed) {
  SplitMix64 rng{seed};
  Samples s;
  while (s.positions.size() < n) {
    const double theta = 2 * std::numbers::pi * rng.uniform(), phi = 2 * std::numbers::pi * rng.uniform();
    if (rng.uniform() * (ring + tube) > ring + tube * std::cos(theta)) continue;
    const Vec3d n_tube{std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi), std::sin(theta)};
    const Vec3d centre{ring * std::cos(phi), ring * std::sin(phi), 0};
    s.positions.push_back(to_float(centre + tube * n_tube));
    s.normals.push_back(n_tube);
  }
  return s;
}

void add_gaussian_noise(Samples& s, double sigma, std::uint64_t seed) {
  SplitMix64 rng{seed};
  for (Vec3f& p : s.positions)
    p = to_float(to_double(p) + Vec3d{sigma * rng.gaussian(), sigma * rng.gaussian(), sigma * rng.gaussian()});
}

double angle_deg(Vec3d a, Vec3d b) {
  const double c = dot(normalize(a), normalize(b));
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180 / std::numbers::pi;
}
/// Angle between the lines along a and b: the error of an unoriented normal.
double line_angle_deg(Vec3d a, Vec3d b) {
  const double d = angle_deg(a, b);
  return std::min(d, 180 - d);
}

// The sampling densities below follow from one estimate. The PCA plane of a neighbourhood on a
// surface of curvature 1/R is tilted from the point's normal by about |c - p| / R, c the
// neighbourhood's centroid, at most the neighbourhood radius r_k over R. k uniform points on a
// cap of area pi r^2 out of N on a sphere of area 4 pi R^2 give r_k = 2 R sqrt(k / N):
// 20,000 points and k = 16 give r_k / R = 0.057, 3.2 degrees for a centroid at the very edge;
// centroids lie much nearer p, so 3 degrees holds with room (about 2 degrees at worst here).
constexpr std::size_t kCurvedSampleCount = 20000;
constexpr double kToleranceDeg = 3.0;

/// The edge-of-neighbourhood bound above, r_k / R in degrees, for n points on area `area` whose
/// smallest radius of curvature is `radius`, with the default k.
double curvature_bound_deg(double area, std::size_t n, double radius) {
  const double k = NormalSettings{}.k;
  return std::sqrt(k * area / (std::numbers::pi * static_cast<double>(n))) / radius * 180 / std::numbers::pi;
}

NormalSettings unoriented() {
  NormalSettings s;
  s.orientation = NormalOrientation::none;
  return s;
}

NormalSettings toward(Vec3d viewpoint) {
  NormalSettings s;
  s.orientation = NormalOrientation::toward_viewpoint;
  s.viewpoint = viewpoint;
  return s;
}

void expect_unoriented_match(const Samples& s, const NormalEstimate& e, double tolerance_deg) {
  ASSERT_EQ(e.normals.size(), s.positions.size());
  for (std::size_t i = 0; i < s.positions.size(); ++i)
    ASSERT_LE(line_angle_deg(to_double(e.normals[i]), s.normals[i]), tolerance_deg) << "point " << i;
}

void expect_unit(const NormalEstimate& e) {
  for (std::size_t i = 0; i < e.normals.size(); ++i)
    ASSERT_NEAR(length(to_double(e.normals[i])), 1.0, 1e-5) << "point " << i;
}

// ---- analytic surfaces ----------------------------------------------------------------------

TEST(EstimateNormals, PlaneMatchesItsNormalUpToSign) {
  const Samples s = tilted_plane(2000, 1);
  const NormalEstimate e = estimate_normals(s.positions, unoriented());
  EXPECT_EQ(e.degenerate, 0u);
  expect_unit(e);
  // No curvature, no noise: only float rounding tilts the fit, far below a degree.
  expect_unoriented_match(s, e, 0.1);
}

TEST(EstimateNormals, PlaneTowardSensorGetsTheSensorsSide) {
  const Samples s = tilted_plane(2000, 2);
  const Vec3d normal = s.normals[0];
  for (double side : {1.0, -1.0}) {
    const Vec3d sensor = kPlaneOrigin + (3.0 * side) * normal + Vec3d{0.5, -0.25, 0};
    const NormalEstimate e = estimate_normals(s.positions, toward(sensor));
    for (std::size_t i = 0; i < s.positions.size(); ++i)
      ASSERT_LE(angle_deg(to_double(e.normals[i]), side * normal), 0.1) << "point " << i << " side " << side;
  }
}

TEST(EstimateNormals, SphereMatchesOutwardNormalsInBothOutwardModes) {
  const Samples s = unit_sphere(kCurvedSampleCount, 3);
  ASSERT_EQ(NormalSettings{}.orientation, NormalOrientation::consistent_outward);  // the default
  for (NormalOrientation mode : {NormalOrientation::consistent_outward, NormalOrientation::away_from_center}) {
    NormalSettings settings;
    settings.orientation = mode;
    const NormalEstimate e = estimate_normals(s.positions, settings);
    EXPECT_EQ(e.degenerate, 0u);
    expect_unit(e);
    for (std::size_t i = 0; i < s.positions.size(); ++i)
      ASSERT_LE(angle_deg(to_double(e.normals[i]), s.normals[i]), kToleranceDeg)
          << "point " << i << ", mode " << static_cast<int>(mode);
  }
}

// A torus has a concave side: there the outward normal faces the axis, which away_from_center gets
// wrong point by point (dot(n, p) = ring cos(theta) + tube < 0 for cos(theta) < -tube / ring). The
// propagation crosses from the outer side, where the per-point rule is right, and the vote is won
// by the outer side (the larger share of the points). What is tested is the sign; the accuracy
// bound is the curvature one, for the tube radius (7.3 degrees: the tube curves twice as much as
// the unit sphere, at a density that keeps the test fast).
TEST(EstimateNormals, ConsistentOutwardOrientsTheConcaveSideOfATorus) {
  constexpr double kRing = 2.0, kTube = 0.5;
  constexpr std::size_t kCount = 50000;
  const Samples s = torus(kCount, kRing, kTube, 15);
  const double bound = curvature_bound_deg(4 * std::numbers::pi * std::numbers::pi * kRing * kTube, kCount, kTube);
  const NormalEstimate consistent = estimate_normals(s.positions, NormalSettings{});
  for (std::size_t i = 0; i < s.positions.size(); ++i)
    ASSERT_LE(angle_deg(to_double(consistent.normals[i]), s.normals[i]), bound) << "point " << i;

  NormalSettings point_by_point;
  point_by_point.orientation = NormalOrientation::away_from_center;
  const NormalEstimate away = estimate_normals(s.positions, point_by_point);
  std::size_t concave = 0, wrong = 0;
  for (std::size_t i = 0; i < s.positions.size(); ++i) {
    const double facing = dot(s.normals[i], to_double(s.positions[i]));
    concave += facing < -0.05 ? 1 : 0;
    wrong += dot(to_double(away.normals[i]), s.normals[i]) < 0 ? 1 : 0;
  }
  EXPECT_GT(concave, s.positions.size() / 10);
  EXPECT_GE(wrong, concave);
}

TEST(EstimateNormals, ConsistentOutwardMakesAnOpenSurfaceAgree) {
  // A plane through the box centre gives the vote no side: only agreement is asked.
  const Samples s = tilted_plane(3000, 16);
  const NormalEstimate e = estimate_normals(s.positions, NormalSettings{});
  for (std::size_t i = 0; i < s.positions.size(); ++i)
    ASSERT_GT(dot(e.normals[i], e.normals[0]), 0.999f) << "point " << i;
}

TEST(EstimateNormals, ConsistentOutwardOrientsEachSeparatePiece) {
  // Two spheres far apart: two pieces of the neighbour graph, each turned by its own vote.
  Samples a = unit_sphere(kCurvedSampleCount / 2, 17);
  const Samples b = unit_sphere(kCurvedSampleCount / 2, 18);
  for (std::size_t i = 0; i < b.positions.size(); ++i) {
    a.positions.push_back(b.positions[i] + Vec3f{5, 1, 0});
    a.normals.push_back(b.normals[i]);
  }
  const NormalEstimate e = estimate_normals(a.positions, NormalSettings{});
  // Half the density of the sphere above: 4.6 degrees at the very edge.
  const double bound = curvature_bound_deg(4 * std::numbers::pi, kCurvedSampleCount / 2, 1.0);
  for (std::size_t i = 0; i < a.positions.size(); ++i)
    ASSERT_LE(angle_deg(to_double(e.normals[i]), a.normals[i]), bound) << "point " << i;
}

TEST(EstimateNormals, SphereTowardItsCentreFacesInward) {
  // A scanner inside a room: every normal must face it.
  const Samples s = unit_sphere(kCurvedSampleCount, 4);
  const Vec3d sensor{0.1, -0.2, 0.05};
  const NormalEstimate e = estimate_normals(s.positions, toward(sensor));
  for (std::size_t i = 0; i < s.positions.size(); ++i) {
    ASSERT_GE(dot(to_double(e.normals[i]), sensor - to_double(s.positions[i])), 0) << "point " << i;
    ASSERT_LE(angle_deg(to_double(e.normals[i]), -s.normals[i]), kToleranceDeg) << "point " << i;
  }
}

TEST(EstimateNormals, CylinderMatchesRadialNormalsUpToSign) {
  const Samples s = unit_cylinder(kCurvedSampleCount, 5);
  const NormalEstimate e = estimate_normals(s.positions, unoriented());
  EXPECT_EQ(e.degenerate, 0u);
  expect_unit(e);
  // The open ends leave one-sided neighbourhoods, which do not matter along the straight axis.
  expect_unoriented_match(s, e, kToleranceDeg);
}

TEST(EstimateNormals, CylinderTowardOutsideSensorFacesIt) {
  const Samples s = unit_cylinder(kCurvedSampleCount, 6);
  const Vec3d sensor{4, 1, 0.5};
  const NormalEstimate e = estimate_normals(s.positions, toward(sensor));
  const double grazing = std::sin(kToleranceDeg * std::numbers::pi / 180);
  std::size_t signs_checked = 0;
  for (std::size_t i = 0; i < s.positions.size(); ++i) {
    const Vec3d to_sensor = normalize(sensor - to_double(s.positions[i]));
    const Vec3d n = to_double(e.normals[i]);
    ASSERT_GE(dot(n, to_sensor), 0) << "point " << i;
    // The analytic normal flipped to face the sensor is the expected one, sign included, wherever
    // the sensor is more than the tolerance away from edge-on; nearer edge-on a normal within
    // tolerance may legitimately have either sign.
    const double facing = dot(s.normals[i], to_sensor);
    if (std::abs(facing) > grazing) {
      ASSERT_LE(angle_deg(n, facing > 0 ? s.normals[i] : -s.normals[i]), kToleranceDeg) << "point " << i;
      ++signs_checked;
    } else {
      ASSERT_LE(line_angle_deg(n, s.normals[i]), kToleranceDeg) << "point " << i;
    }
  }
  // Both the near side (outward) and the far side (inward) were checked.
  EXPECT_GT(signs_checked, s.positions.size() * 9 / 10);
}

// ---- noise ----------------------------------------------------------------------------------

// Gaussian noise of sigma = 0.1 % of the radius (or of the plane's half-width) on every coordinate.
// A plane fit through k points of per-axis rms spread a, each off the plane by sigma, has a slope
// error of about sigma / (sqrt(k) a) per axis. Here a ~ r_k / 2 = 0.028 (see above), so
// 1e-3 / (4 * 0.028) = 0.009 rad = 0.5 degrees. Adding the curvature error (2 degrees at worst)
// to 3 of those (the 99.7 % point of one axis) gives 3.5 degrees: we ask 99 % of points within
// 5 degrees, and every point within 8 (5 standard deviations plus the curvature bound, rounded up).
TEST(EstimateNormals, NoiseOfOneThousandthTiltsFewNormalsPastFiveDegrees) {
  struct Case {
    const char* name;
    Samples samples;
  };
  std::vector<Case> cases;
  cases.push_back({"plane", tilted_plane(kCurvedSampleCount / 4, 7)});
  cases.push_back({"sphere", unit_sphere(kCurvedSampleCount, 8)});
  cases.push_back({"cylinder", unit_cylinder(kCurvedSampleCount, 9)});
  for (Case& c : cases) {
    add_gaussian_noise(c.samples, 1e-3, 10);
    const NormalEstimate e = estimate_normals(c.samples.positions, unoriented());
    std::size_t within_5 = 0;
    for (std::size_t i = 0; i < e.normals.size(); ++i) {
      const double error = line_angle_deg(to_double(e.normals[i]), c.samples.normals[i]);
      ASSERT_LE(error, 8.0) << c.name << " point " << i;
      within_5 += error <= 5.0 ? 1 : 0;
    }
    EXPECT_GE(within_5, e.normals.size() * 99 / 100) << c.name;
  }
}

// A clean sample of a mesh has the normals of its faces, which bend across the 16 nearest of a
// point on a curved part: the even plane of those 16 averages the faces around it, the plane of
// the nearest few (the refit of flat neighbourhoods, kNearestFlatness in estimate_normals.cpp)
// keeps the point's own. On 10^5 points of the cow the median error was 2.43 degrees with even
// weights, 1.70 with the refit; 15,526 and 14,640 points were more than 10 degrees off (creases
// and thin parts, most of them not flat, so not refitted). Deterministic: seeded sample, and an
// estimate that does not depend on the threads.
TEST(EstimateNormals, CleanMeshSamplesFollowTheirOwnFacesWhereTheSurfaceBends) {
  SampleSettings sampling;
  sampling.count = 100000;
  const PointCloud cow = sample_mesh(read_mesh(test::data_path("cow.ply")), sampling);
  const NormalEstimate e = estimate_normals(cow.positions, unoriented());
  std::vector<double> errors;
  for (std::size_t i = 0; i < cow.size(); ++i)
    errors.push_back(line_angle_deg(to_double(e.normals[i]), to_double(cow.normals[i])));
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2];
  const auto past_10 = static_cast<std::size_t>(errors.end() - std::upper_bound(errors.begin(), errors.end(), 10.0));
  std::printf("cow, 100000 points: median normal error %.2f degrees, %zu past 10 degrees\n", median, past_10);
  EXPECT_LE(median, 2.0);
  EXPECT_LE(past_10, 15000u);
}

// Noise of 5 spacings: 20000 points on a 2 x 2 square (spacing ~0.014 by area), sigma 0.07. The
// 16 nearest (radius ~0.04) are a blob, not a plane, so one scale gets the normal wrong; the
// coarser scales fit every 4th, 16th, ... point (radius x 2, x 4, ...) and reach flat ones at
// 1 in 256 (radius ~0.5, 7 sigma). Thickness is then the noise: the rms distance from the fitted
// plane is sigma, less the part the fit absorbs (k = 16 points: about (1 - 3/16) sigma^2).
TEST(EstimateNormals, CoarserScalesFitANoisyPlaneAndMeasureItsNoise) {
  Samples s = tilted_plane(20000, 21);
  const double sigma = 0.07;
  add_gaussian_noise(s, sigma, 22);
  NormalSettings one = unoriented();
  one.scales = 1;
  const NormalSettings several = unoriented();  // the default scales
  auto within_10_deg = [&](const NormalEstimate& e) {
    std::size_t good = 0;
    for (std::size_t i = 0; i < e.normals.size(); ++i) good += line_angle_deg(to_double(e.normals[i]), s.normals[i]) <= 10;
    return static_cast<double>(good) / static_cast<double>(e.normals.size());
  };
  const NormalEstimate single = estimate_normals(s.positions, one);
  const NormalEstimate multi = estimate_normals(s.positions, several);
  EXPECT_LT(within_10_deg(single), 0.5);
  EXPECT_GT(within_10_deg(multi), 0.85);  // the square's border and the flat-enough cut leave a few
  std::vector<float> t = multi.thickness;
  std::nth_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.size() / 2), t.end());
  const double median = t[t.size() / 2];
  EXPECT_GT(median, 0.75 * sigma);
  EXPECT_LT(median, 1.15 * sigma);
}

// A LiDAR scan of the floor y = 0: 41 scan lines along x from `corner`, `line_gap` apart, each of
// `points` points `point_gap` apart, moved by range noise (sigma 0.004) along `ray`. Returns the
// share of the estimated normals within 10 degrees of the floor's.
double scan_line_floor_share(std::uint64_t seed, Vec3d ray, Vec3d corner, int points, double point_gap, double line_gap) {
  SplitMix64 rng{seed};
  Samples s;
  for (int line = 0; line <= 40; ++line)
    for (int j = 0; j < points; ++j) {
      const double range_error = 0.004 * rng.gaussian();
      s.positions.push_back(to_float(corner + Vec3d{point_gap * j, 0, line_gap * line} + range_error * ray));
      s.normals.push_back({0, 1, 0});
    }
  const NormalEstimate e = estimate_normals(s.positions, unoriented());
  std::size_t within_10 = 0;
  for (std::size_t i = 0; i < e.normals.size(); ++i)
    within_10 += line_angle_deg(to_double(e.normals[i]), s.normals[i]) <= 10 ? 1 : 0;
  return static_cast<double>(within_10) / static_cast<double>(e.normals.size());
}

// Scan lines 0.05 apart, points 0.005 apart along each, and range noise along rays that meet the
// floor 14 degrees from it. The 16 nearest of a point lie on its own line, spread across it only
// by the noise, in the plane of the line and the rays: flat enough by the flatness test, but that
// plane's normal is 76 degrees off the floor's. Such a strip (its second axis under 0.3 of its
// first) tries the coarser scales, whose neighbourhoods span several lines (estimate_normals.cpp,
// kStripElongation).
TEST(EstimateNormals, ScanLinesOfAFloorFitTheFloorNotTheLine) {
  const double share = scan_line_floor_share(31, normalize(Vec3d{0, -0.25, 1}), {-1, 0, -1}, 401, 0.005, 0.05);
  // Measured: every normal within 10 degrees; 0.238 of them before the strip test.
  EXPECT_GT(share, 0.95) << share;
}

// The same floor near the sensor: scan lines 0.02 apart, points 0.002 apart along each, closer
// than the range noise (along rays 37 degrees from the floor), which spreads the 16 nearest along
// the rays into a sheet too wide to count as a strip, its normal far off the floor's. Less even
// than a disk, such a neighbourhood tries the coarser scales, and takes the first flat one, which
// spans several lines, where it disagrees (estimate_normals.cpp, kScanLineSuspect). Measured:
// 0.990 of the normals within 10 degrees, 0.861 before.
TEST(EstimateNormals, ScanLinesDenserThanTheirRangeNoiseFitTheFloor) {
  const double share = scan_line_floor_share(37, normalize(Vec3d{0, -0.75, 1}), {-0.5, 0, -0.4}, 501, 0.002, 0.02);
  EXPECT_GT(share, 0.97) << share;
}

TEST(EstimateNormals, ThicknessOfACleanPlaneIsRoundingAndProgressCountsEveryPoint) {
  const Samples s = tilted_plane(20000, 23);
  std::size_t calls = 0, last_done = 0, total_seen = 0;
  bool increasing = true;
  const NormalEstimate e = estimate_normals(s.positions, unoriented(), [&](std::size_t done, std::size_t total) {
    ++calls;
    increasing = increasing && done > last_done;
    last_done = done;
    total_seen = total;
  });
  for (float t : e.thickness) ASSERT_LT(t, 1e-6f);  // float coordinates of points on an exact plane
  EXPECT_GE(calls, 4u);  // 20000 points in chunks of 4096
  EXPECT_TRUE(increasing);
  EXPECT_EQ(last_done, s.positions.size());
  EXPECT_EQ(total_seen, s.positions.size());
}

// ---- threads --------------------------------------------------------------------------------

TEST(EstimateNormals, ThreadCountDoesNotChangeTheResult) {
  Samples s = unit_sphere(kCurvedSampleCount, 11);  // ten chunks of work: threads really share it
  add_gaussian_noise(s, 1e-3, 12);
  for (double radius : {0.0, 0.04}) {
    NormalSettings settings;
    settings.radius = radius;  // 0.04 < r_k: some points lose neighbours, some become degenerate
    settings.threads = 1;
    const NormalEstimate one = estimate_normals(s.positions, settings);
    for (int threads : {2, 3, 0}) {
      settings.threads = threads;
      const NormalEstimate many = estimate_normals(s.positions, settings);
      EXPECT_EQ(many.degenerate, one.degenerate) << threads << " threads, radius " << radius;
      if (radius > 0) {
        EXPECT_GT(many.degenerate, 0u);
      }
      ASSERT_EQ(many.normals.size(), one.normals.size());
      for (std::size_t i = 0; i < one.normals.size(); ++i)
        ASSERT_TRUE(many.normals[i] == one.normals[i]) << "point " << i << ", " << threads << " threads";
    }
  }
}

// ---- neighbourhoods: k and radius -------------------------------------------------------------

/// The unit grid {0..n-1}^2 at z = 0.
std::vector<Vec3f> unit_grid(int n) {
  std::vector<Vec3f> points;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) points.push_back({static_cast<float>(x), static_cast<float>(y), 0});
  return points;
}

TEST(EstimateNormals, RadiusBelowTheSpacingLeavesEveryPointDegenerate) {
  const std::vector<Vec3f> grid = unit_grid(10);
  NormalSettings settings = toward({0, 0, 10});
  settings.radius = 0.9;  // each point's only neighbour within 0.9 is itself
  const NormalEstimate e = estimate_normals(grid, settings);
  EXPECT_EQ(e.degenerate, grid.size());
  // Degenerate normals point at the sensor.
  for (std::size_t i = 0; i < grid.size(); ++i)
    ASSERT_LE(angle_deg(to_double(e.normals[i]), Vec3d{0, 0, 10} - to_double(grid[i])), 1e-3) << "point " << i;
}

TEST(EstimateNormals, RadiusAboveTheSpacingFitsThePlane) {
  const std::vector<Vec3f> grid = unit_grid(10);
  NormalSettings settings = toward({0, 0, -10});
  settings.radius = 1.0;  // the point and its 4 edge neighbours (2 or 3 on the border): a plane
  const NormalEstimate e = estimate_normals(grid, settings);
  EXPECT_EQ(e.degenerate, 0u);
  for (std::size_t i = 0; i < grid.size(); ++i)
    ASSERT_LE(angle_deg(to_double(e.normals[i]), {0, 0, -1}), 1e-3) << "point " << i;
}

TEST(EstimateNormals, RadiusKeepsAFarSurfaceOutOfTheFit) {
  // A lone point 0.5 above the middle of a plane of spacing 0.1: with k nearest only, its
  // neighbours are plane points below it, which give it a plane. With a radius of 0.3 it has only
  // itself and is degenerate instead of borrowing that plane; the plane points keep theirs.
  std::vector<Vec3f> points = unit_grid(11);
  for (Vec3f& p : points) p = p * 0.1f;
  points.push_back({0.5f, 0.5f, 0.5f});
  NormalSettings settings = toward({0.5, 0.5, 2});
  EXPECT_EQ(estimate_normals(points, settings).degenerate, 0u);
  settings.radius = 0.3;
  const NormalEstimate e = estimate_normals(points, settings);
  EXPECT_EQ(e.degenerate, 1u);
  EXPECT_TRUE(e.normals.back() == (Vec3f{0, 0, 1}));  // toward the sensor straight above
}

TEST(EstimateNormals, KLargerThanTheCloudUsesEveryPoint) {
  const Samples s = tilted_plane(5, 13);
  NormalSettings settings = unoriented();
  settings.k = 1000;
  const NormalEstimate e = estimate_normals(s.positions, settings);
  EXPECT_EQ(e.degenerate, 0u);
  expect_unoriented_match(s, e, 0.1);
}

// ---- degenerate inputs ----------------------------------------------------------------------

TEST(EstimateNormals, EmptyInputGivesEmptyResult) {
  const NormalEstimate e = estimate_normals({}, NormalSettings{});
  EXPECT_TRUE(e.normals.empty());
  EXPECT_EQ(e.degenerate, 0u);
}

TEST(EstimateNormals, OneOrTwoPointsFaceTheSensor) {
  const Vec3d sensor{1, 2, 3};
  for (std::size_t n : {1u, 2u}) {
    const std::vector<Vec3f> both{{0, 0, 0}, {1, 0, 0}};
    const std::vector<Vec3f> points(both.begin(), both.begin() + static_cast<std::ptrdiff_t>(n));
    const NormalEstimate e = estimate_normals(points, toward(sensor));
    EXPECT_EQ(e.degenerate, n);
    for (std::size_t i = 0; i < n; ++i)
      EXPECT_LE(angle_deg(to_double(e.normals[i]), sensor - to_double(points[i])), 1e-3) << n << " points";
  }
}

TEST(EstimateNormals, PointsOnALineGetNormalsAcrossItFacingTheSensor) {
  std::vector<Vec3f> line;
  for (int i = 0; i < 50; ++i) line.push_back({static_cast<float>(i) * 0.1f, 0, 0});
  const NormalEstimate e = estimate_normals(line, toward({2.5, 5, 0}));
  EXPECT_EQ(e.degenerate, line.size());
  // The direction to the sensor made perpendicular to the x axis is +y for every point.
  for (std::size_t i = 0; i < line.size(); ++i)
    ASSERT_LE(angle_deg(to_double(e.normals[i]), {0, 1, 0}), 1e-3) << "point " << i;
}

TEST(EstimateNormals, CoincidentPointsFallBackToPlusZ) {
  // All on one spot: no plane, and the box centre is the point itself, so the preferred direction
  // is zero and the documented fallback +z is used.
  const std::vector<Vec3f> spot(20, Vec3f{1, 2, 3});
  const NormalEstimate e = estimate_normals(spot, NormalSettings{});
  EXPECT_EQ(e.degenerate, spot.size());
  for (const Vec3f& n : e.normals) EXPECT_TRUE(n == (Vec3f{0, 0, 1}));
}

TEST(EstimateNormals, SensorOnTheSurfaceStillGivesUnitNormals) {
  const std::vector<Vec3f> grid = unit_grid(6);
  const NormalEstimate e = estimate_normals(grid, toward(to_double(grid[14])));
  EXPECT_EQ(e.degenerate, 0u);
  expect_unit(e);
  for (const Vec3f& n : e.normals) EXPECT_NEAR(std::abs(n.z), 1.0f, 1e-6f);
}

// ---- errors ---------------------------------------------------------------------------------

ErrorKind kind_of(const std::vector<Vec3f>& points, const NormalSettings& settings) {
  try {
    estimate_normals(points, settings);
  } catch (const Error& e) {
    return e.kind();
  }
  ADD_FAILURE() << "no Error thrown";
  return ErrorKind::write_failed;
}

TEST(EstimateNormals, RejectsBadSettings) {
  const std::vector<Vec3f> grid = unit_grid(4);
  auto with = [](auto change) {
    NormalSettings s;
    change(s);
    return s;
  };
  EXPECT_EQ(kind_of(grid, with([](NormalSettings& s) { s.k = 2; })), ErrorKind::bad_argument);
  EXPECT_EQ(kind_of(grid, with([](NormalSettings& s) { s.k = 1001; })), ErrorKind::bad_argument);
  EXPECT_EQ(kind_of(grid, with([](NormalSettings& s) { s.radius = -1; })), ErrorKind::bad_argument);
  EXPECT_EQ(kind_of(grid, with([](NormalSettings& s) { s.radius = std::nan(""); })), ErrorKind::bad_argument);
  EXPECT_EQ(kind_of(grid, with([](NormalSettings& s) { s.radius = INFINITY; })), ErrorKind::bad_argument);
  EXPECT_EQ(kind_of(grid, with([](NormalSettings& s) { s.threads = -1; })), ErrorKind::bad_argument);
  EXPECT_EQ(kind_of(grid, with([](NormalSettings& s) { s.threads = kMaxNormalThreads + 1; })),
            ErrorKind::bad_argument);
  EXPECT_EQ(kind_of(grid, with([](NormalSettings& s) {
              s.orientation = NormalOrientation::toward_viewpoint;
              s.viewpoint.y = std::nan("");
            })),
            ErrorKind::bad_argument);
  // The boundaries themselves are accepted, and an unused viewpoint is not checked.
  NormalSettings edge;
  edge.k = kMinNormalNeighbours;
  edge.viewpoint.x = std::nan("");
  EXPECT_NO_THROW(estimate_normals(grid, edge));
  edge.k = kMaxNormalNeighbours;
  edge.threads = kMaxNormalThreads;
  EXPECT_NO_THROW(estimate_normals(grid, edge));
}

TEST(EstimateNormals, NonFinitePositionsGetNoNormalAndTheRestAreUnchanged) {
  std::vector<Vec3f> grid = unit_grid(6);
  const NormalEstimate clean = estimate_normals(grid, NormalSettings{});
  // Appended points with NaN and infinite coordinates: nobody's neighbours, so the others keep
  // exactly their normals; theirs is the zero vector.
  grid.push_back({0.5f, std::nanf(""), 0});
  grid.push_back({0, 0, -INFINITY});
  const NormalEstimate e = estimate_normals(grid, NormalSettings{});
  ASSERT_EQ(e.normals.size(), grid.size());
  EXPECT_EQ(e.without_position, 2u);
  for (std::size_t i = 0; i < clean.normals.size(); ++i) EXPECT_EQ(e.normals[i], clean.normals[i]) << i;
  EXPECT_EQ(e.normals[grid.size() - 2], (Vec3f{0, 0, 0}));
  EXPECT_EQ(e.normals[grid.size() - 1], (Vec3f{0, 0, 0}));
  EXPECT_EQ(e.thickness[grid.size() - 1], 0.0f);
}

TEST(EstimateNormals, OrientTowardAndAwayFlipOnlyWrongSigns) {
  const Samples s = unit_sphere(200, 14);
  std::vector<Vec3f> normals;
  std::size_t inward = 0;
  for (std::size_t i = 0; i < s.normals.size(); ++i) {
    const bool flip = i % 3 == 0;
    normals.push_back(to_float(flip ? -s.normals[i] : s.normals[i]));
    inward += flip ? 1 : 0;
  }
  EXPECT_EQ(orient_normals_away_from(s.positions, normals, {0, 0, 0}), inward);
  for (std::size_t i = 0; i < normals.size(); ++i) ASSERT_TRUE(normals[i] == to_float(s.normals[i])) << i;
  EXPECT_EQ(orient_normals_away_from(s.positions, normals, {0, 0, 0}), 0u);
  // From the centre, every outward normal faces away: all flip, then none.
  EXPECT_EQ(orient_normals_toward(s.positions, normals, {0, 0, 0}), normals.size());
  for (std::size_t i = 0; i < normals.size(); ++i) ASSERT_TRUE(normals[i] == to_float(-s.normals[i])) << i;
  EXPECT_EQ(orient_normals_toward(s.positions, normals, {0, 0, 0}), 0u);
}

// ---- the command --------------------------------------------------------------------------------

TEST(EstimateNormalsCli, WritesNormalsFacingTheSensorAndKeepsColours) {
  test::TempDir dir;
  PointCloud cloud;
  cloud.positions = unit_grid(12);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    cloud.colors.push_back({static_cast<std::uint8_t>(i), 7, static_cast<std::uint8_t>(255 - i)});
  write_point_cloud(dir.file("grid.ply"), cloud);

  std::string output;
  ASSERT_EQ(test::run_command(test::cli_path() + " normals " + dir.file("grid.ply") + " -o " + dir.file("out.ply") +
                                  " --sensor 5,5,-3 --k 8 --threads 2",
                              &output),
            0)
      << output;
  const PointCloud result = read_point_cloud(dir.file("out.ply"));
  ASSERT_EQ(result.size(), cloud.size());
  ASSERT_TRUE(result.has_normals());
  EXPECT_EQ(result.colors, cloud.colors);
  for (const Vec3f& n : result.normals) ASSERT_LE(angle_deg(to_double(n), {0, 0, -1}), 1e-3);

  // Default orientation (outward), and away-from-center: points on the six faces of the cube
  // [-1, 1]^3, kept 0.4 from its edges so that each point's 6 nearest lie on its own face (within
  // 0.4, while other faces are 0.57 away): every normal must point out of the cube.
  PointCloud box;
  for (int face = 0; face < 6; ++face)
    for (int a = -3; a <= 3; ++a)
      for (int b = -3; b <= 3; ++b) {
        const float u = static_cast<float>(a) * 0.2f, v = static_cast<float>(b) * 0.2f;
        const float w = face % 2 ? 1.0f : -1.0f;
        box.positions.push_back(face / 2 == 0 ? Vec3f{w, u, v} : (face / 2 == 1 ? Vec3f{u, w, v} : Vec3f{u, v, w}));
      }
  write_point_cloud(dir.file("box.xyz"), box);
  for (const char* orient : {"", " --orient away-from-center"}) {
    ASSERT_EQ(test::run_command(test::cli_path() + " normals " + dir.file("box.xyz") + " -o " + dir.file("box.ply") +
                                    " --k 6 -q" + orient,
                                &output),
              0)
        << output;
    EXPECT_TRUE(output.empty()) << output;
    const PointCloud oriented = read_point_cloud(dir.file("box.ply"));
    ASSERT_EQ(oriented.size(), box.size());
    for (std::size_t i = 0; i < box.size(); ++i)
      ASSERT_GT(dot(oriented.normals[i], box.positions[i]), 0.99f) << "point " << i << orient;
  }
}

TEST(EstimateNormalsCli, BadOptionsAndInputsGiveDistinctExitCodes) {
  test::TempDir dir;
  PointCloud cloud;
  cloud.positions = unit_grid(5);
  write_point_cloud(dir.file("grid.ply"), cloud);
  const std::string in = dir.file("grid.ply"), out = " -o " + dir.file("out.ply");
  std::string output;
  EXPECT_EQ(test::run_command(test::cli_path() + " normals " + in + out + " --k 2", &output), 2) << output;
  EXPECT_EQ(test::run_command(test::cli_path() + " normals " + in + out + " --radius -1", &output), 2) << output;
  EXPECT_EQ(test::run_command(test::cli_path() + " normals " + in + out + " --sensor 1,2", &output), 2) << output;
  EXPECT_EQ(test::run_command(test::cli_path() + " normals " + in + out + " --sensor 1,2,3 --camera " +
                                  dir.file("c.json"),
                              &output),
            2)
      << output;
  EXPECT_EQ(test::run_command(test::cli_path() + " normals " + in + out + " --orient sideways", &output), 2) << output;
  EXPECT_EQ(test::run_command(test::cli_path() + " normals " + in + out + " --orient none --sensor 1,2,3", &output), 2)
      << output;
  EXPECT_EQ(test::run_command(test::cli_path() + " normals " + dir.file("missing.ply") + out, &output), 3) << output;
  EXPECT_NE(output.find("missing.ply"), std::string::npos) << output;
  test::write_text(dir.file("a_file"), "x");  // a folder cannot be made where a file is
  EXPECT_EQ(test::run_command(test::cli_path() + " normals " + in + " -o " + dir.file("a_file/folder/out.ply"), &output),
            4)
      << output;
}

}  // namespace
}  // namespace pointvis
