// estimate_point_spacing against a brute-force oracle (every pair measured) and on clouds whose
// spacing is known by construction.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "pointvis/visibility.h"
#include "test_support.h"

namespace pointvis {
namespace {

// The median over every point of its distance to its nearest other point at a distance > 0,
// measuring all pairs, with the same arithmetic as the estimate (double).
double brute_force_spacing(const std::vector<Vec3f>& p) {
  std::vector<double> nearest;
  for (std::size_t i = 0; i < p.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < p.size(); ++j) {
      const double dx = double(p[j].x) - p[i].x, dy = double(p[j].y) - p[i].y, dz = double(p[j].z) - p[i].z;
      const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (d > 0) best = std::min(best, d);
    }
    if (std::isfinite(best)) nearest.push_back(best);
  }
  if (nearest.empty()) return 0;
  std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2), nearest.end());
  return nearest[nearest.size() / 2];
}

std::vector<Vec3f> uniform_cube(std::size_t n, float side, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, side);
  std::vector<Vec3f> p(n);
  for (Vec3f& q : p) q = {u(rng), u(rng), u(rng)};
  return p;
}

// With every point in the sample the estimate is the whole cloud's median, exactly: compared with
// all pairs on a surface, a volume (which starts the search radius too small), a curve (too
// large), a cloud of two clusters far apart, and one with duplicates.
TEST(PointSpacing, EqualsBruteForceWhenEveryPointIsSampled) {
  std::vector<std::vector<Vec3f>> clouds;
  clouds.push_back(test::random_sphere({1, 2, 3}, 2, 1500, 4).positions);
  clouds.push_back(uniform_cube(1500, 3, 5));
  {
    std::vector<Vec3f> curve;
    std::mt19937 rng(6);
    std::uniform_real_distribution<float> t(0, 20);
    for (int i = 0; i < 1500; ++i) {
      const float s = t(rng);
      curve.push_back({s, std::sin(s), 0.1f * s});
    }
    clouds.push_back(curve);
  }
  {
    std::vector<Vec3f> clusters = test::random_sphere({0, 0, 0}, 0.01f, 1000, 7).positions;
    for (Vec3f p : test::random_sphere({1000, 0, 0}, 5, 500, 8).positions) clusters.push_back(p);
    clouds.push_back(clusters);
  }
  {
    std::vector<Vec3f> doubled = test::random_sphere({0, 0, 0}, 1, 700, 9).positions;
    const std::size_t half = doubled.size();
    for (std::size_t i = 0; i < half; ++i) doubled.push_back(doubled[i]);
    clouds.push_back(doubled);
  }
  for (std::size_t c = 0; c < clouds.size(); ++c) {
    SCOPED_TRACE("cloud " + std::to_string(c));
    const std::vector<Vec3f>& p = clouds[c];
    EXPECT_DOUBLE_EQ(estimate_point_spacing(p, p.size()), brute_force_spacing(p));
  }
}

// A regular grid: every point's nearest neighbour is at the grid step, on a plane and in a volume,
// axis-aligned or not, with the default sample.
TEST(PointSpacing, RecoversTheStepOfRegularGrids) {
  EXPECT_NEAR(estimate_point_spacing(test::grid_plane(0, 9.9f, 0, 4.9f, 1, 100, 50).positions), 0.1, 1e-5);
  EXPECT_NEAR(estimate_point_spacing(test::grid_plane(-50, 50, -20, 20, 3, 401, 161).positions), 0.25, 1e-5);
  std::vector<Vec3f> volume, tilted;
  const float step = 0.02f, c = std::cos(0.5f), s = std::sin(0.5f);
  for (int z = 0; z < 30; ++z)
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 30; ++x) {
        const Vec3f p{static_cast<float>(x) * step, static_cast<float>(y) * step, static_cast<float>(z) * step};
        volume.push_back(p);
        tilted.push_back({c * p.x - s * p.y + 7, s * p.x + c * p.y - 3, p.z});
      }
  EXPECT_NEAR(estimate_point_spacing(volume), step, 1e-6);
  EXPECT_NEAR(estimate_point_spacing(tilted), step, 1e-6);
}

// A jittered grid (each point moved up to 10 % of the step in x and y): the default 2048-point
// sample's median is within 3 % of the whole cloud's, which the brute force gives.
TEST(PointSpacing, SampleOfAJitteredGridIsWithinThreePercentOfTheWholeCloud) {
  std::vector<Vec3f> p;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> jitter(-0.1f, 0.1f);
  for (int y = 0; y < 50; ++y)
    for (int x = 0; x < 50; ++x) p.push_back({static_cast<float>(x) + jitter(rng), static_cast<float>(y) + jitter(rng), 0.5f * jitter(rng)});
  const double whole = brute_force_spacing(p);
  EXPECT_GT(whole, 0.75);
  EXPECT_LT(whole, 1.0);
  EXPECT_NEAR(estimate_point_spacing(p), whole, 0.03 * whole);
  EXPECT_EQ(estimate_point_spacing(p), estimate_point_spacing(p)) << "deterministic";
}

// The pass over the points runs in ranges on several threads (above 2^18 points): the answer is
// the one thread's, bit for bit, whatever the number of threads and the sample.
TEST(PointSpacing, SameAnswerOnEveryNumberOfThreads) {
  std::vector<Vec3f> p = test::random_sphere({1, -2, 0.5f}, 3, 600000, 12).positions;
  for (Vec3f q : uniform_cube(100000, 6, 13)) p.push_back(q);
  for (const std::size_t samples : {std::size_t{2048}, std::size_t{20000}}) {
    SCOPED_TRACE(std::to_string(samples) + " samples");
    const double one = estimate_point_spacing(p, samples, 3, 1);
    EXPECT_GT(one, 0);
    for (const int threads : {2, 3, 0}) EXPECT_EQ(estimate_point_spacing(p, samples, 3, threads), one) << threads;
  }
}

TEST(PointSpacing, DegenerateClouds) {
  EXPECT_EQ(estimate_point_spacing(std::vector<Vec3f>{{1, 2, 3}}), 0.0);
  EXPECT_EQ(estimate_point_spacing(std::vector<Vec3f>(100, Vec3f{1, 2, 3})), 0.0);
  EXPECT_DOUBLE_EQ(estimate_point_spacing(std::vector<Vec3f>{{0, 0, 0}, {0, 3, 4}}), 5.0);
  // 99 points at one spot and one elsewhere: the samples at the spot have the far point as their
  // nearest point at a distance.
  std::vector<Vec3f> lump(99, Vec3f{0, 0, 0});
  lump.push_back({0, 0, 2});
  EXPECT_DOUBLE_EQ(estimate_point_spacing(lump), 2.0);
}

}  // namespace
}  // namespace pointvis
