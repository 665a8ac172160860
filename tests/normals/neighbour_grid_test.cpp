// The grid's k nearest against brute force (every point measured, sorted by squared distance,
// ties to the lower index) on clouds that stress it: a surface, a cluster 1000x denser than the
// rest, isolated far points, duplicates, non-finite entries, k above the cloud's size.
#include "normals/neighbour_grid.h"
#include "pointvis/visibility.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

namespace pointvis {
namespace {

std::uint64_t next(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double uniform(std::uint64_t& state) { return static_cast<double>(next(state) >> 11) * 0x1.0p-53; }

struct Neighbours {
  std::vector<std::uint32_t> indices;
  std::vector<float> d2;
};

Neighbours brute_force(const std::vector<Vec3f>& points, Vec3f q, std::size_t k) {
  std::vector<std::pair<float, std::uint32_t>> all;
  for (std::uint32_t i = 0; i < points.size(); ++i) {
    if (!is_finite(points[i])) continue;
    const float dx = points[i].x - q.x, dy = points[i].y - q.y, dz = points[i].z - q.z;
    all.push_back({(dx * dx + dy * dy) + dz * dz, i});
  }
  const std::size_t kept = std::min(k, all.size());
  std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(kept), all.end());
  Neighbours n;
  for (std::size_t m = 0; m < std::min(k, all.size()); ++m) {
    n.d2.push_back(all[m].first);
    n.indices.push_back(all[m].second);
  }
  return n;
}

// Queries every `stride`-th point of the grid's order: with 1, each query starts from the one
// before it (the search's shortcut); with 3, the grid's order mixes regions more.
void expect_exact(const std::vector<Vec3f>& points, double cell, std::size_t k, std::size_t stride = 3) {
  const detail::NeighbourGrid grid(points, cell);
  detail::NeighbourGrid::Scratch scratch;
  std::vector<std::uint32_t> indices(k);
  std::vector<float> d2(k);
  std::vector<Vec3f> at(k);
  std::size_t checked = 0;
  for (std::size_t j = 0; j < grid.size(); j += stride) {
    const std::uint32_t i = grid.order()[j];
    const std::size_t found = grid.nearest(j, k, indices.data(), d2.data(), scratch, at.data());
    const Neighbours expected = brute_force(points, points[i], k);
    ASSERT_EQ(found, expected.indices.size()) << "point " << i;
    for (std::size_t m = 0; m < found; ++m) {
      ASSERT_EQ(indices[m], expected.indices[m]) << "point " << i << ", neighbour " << m;
      ASSERT_EQ(d2[m], expected.d2[m]);
      ASSERT_EQ(at[m], points[indices[m]]);
    }
    ++checked;
  }
  EXPECT_GT(checked, 0u);
}

// n points evenly at random on the unit sphere, from the generator's `state`.
std::vector<Vec3f> unit_sphere(std::size_t n, std::uint64_t state) {
  std::vector<Vec3f> points;
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 2 * uniform(state) - 1, phi = 6.283185307179586 * uniform(state), r = std::sqrt(1 - z * z);
    points.push_back(to_float(Vec3d{r * std::cos(phi), r * std::sin(phi), z}));
  }
  return points;
}

TEST(NeighbourGrid, MatchesBruteForceOnASphereAtEveryCellSize) {
  const std::vector<Vec3f> points = unit_sphere(3000, 1);
  for (double cell : {0.01, 0.05, 0.2, 1.0, 5.0}) expect_exact(points, cell, 16);
}

TEST(NeighbourGrid, MatchesBruteForceWithADenseClusterFarPointsAndDuplicates) {
  std::uint64_t state = 7;
  std::vector<Vec3f> points;
  for (int i = 0; i < 1500; ++i) points.push_back(to_float(Vec3d{uniform(state), 0, uniform(state)}));  // a plane
  for (int i = 0; i < 1500; ++i)  // 1000x denser in a corner
    points.push_back(to_float(Vec3d{0.3 + 0.01 * uniform(state), 0.001 * uniform(state), 0.3 + 0.01 * uniform(state)}));
  for (int i = 0; i < 20; ++i) points.push_back(to_float(Vec3d{10 * uniform(state), 50 + uniform(state), -20 * uniform(state)}));
  for (int i = 0; i < 30; ++i) points.push_back(points[static_cast<std::size_t>(i) * 7]);  // exact duplicates
  points.push_back({std::numeric_limits<float>::quiet_NaN(), 0, 0});
  points.push_back({0, std::numeric_limits<float>::infinity(), 0});
  for (double cell : {0.002, 0.03, 0.5}) expect_exact(points, cell, 12);
  const detail::NeighbourGrid grid(points, 0.03);
  EXPECT_EQ(grid.size(), points.size() - 2);  // the non-finite ones are left out
}

// Quantised coordinates (a LAS file's integer grid) put many neighbours at equal distances, in
// different cells: the order among them, and which of them make the k-th place, go by index.
TEST(NeighbourGrid, MatchesBruteForceOnALatticeWhereDistancesTieEverywhere) {
  std::vector<Vec3f> points;
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x)
        points.push_back({0.01f * static_cast<float>(x), 0.01f * static_cast<float>(y), 0.01f * static_cast<float>(z)});
  std::uint64_t state = 5;
  // The input order unrelated to space.
  for (std::size_t i = points.size() - 1; i > 0; --i) std::swap(points[i], points[next(state) % (i + 1)]);
  for (double cell : {0.01, 0.025, 0.1}) {
    expect_exact(points, cell, 16, 1);
    expect_exact(points, cell, 7, 1);
  }
}

// Lists longer than search's insertion (64) are selected by partitions: 100 and 1000 nearest, on
// every query in order and on a sample that mixes regions, with duplicates and on a lattice whose
// distances tie everywhere.
TEST(NeighbourGrid, MatchesBruteForceForLongLists) {
  std::uint64_t state = 12;
  std::vector<Vec3f> points = unit_sphere(2500, 11);
  for (int i = 0; i < 40; ++i) points.push_back(points[static_cast<std::size_t>(i) * 13]);  // exact duplicates
  for (const std::size_t k : {65, 100, 1000}) {
    expect_exact(points, 0.05, k, 1);
    expect_exact(points, 0.2, k, 7);
  }
  std::vector<Vec3f> lattice;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 30; ++x) lattice.push_back({0.01f * static_cast<float>(x), 0.01f * static_cast<float>(y), 0});
  for (std::size_t i = lattice.size() - 1; i > 0; --i) std::swap(lattice[i], lattice[next(state) % (i + 1)]);
  expect_exact(lattice, 0.02, 100, 1);
}

// A noisy shell fills a volume: grid_for_neighbours builds its grid again with cells from the
// measured k-th distances, and the answers stay the brute-force ones.
TEST(NeighbourGrid, ForANoisyCloudItsCellsFollowThePointsAndTheAnswersStayExact) {
  std::uint64_t state = 9;
  std::vector<Vec3f> points;
  for (int i = 0; i < 6000; ++i) {
    const double z = 2 * uniform(state) - 1, phi = 6.283185307179586 * uniform(state), r = std::sqrt(1 - z * z);
    const double noise = 1 + 0.05 * (uniform(state) + uniform(state) + uniform(state) - 1.5);
    points.push_back(to_float(Vec3d{noise * r * std::cos(phi), noise * r * std::sin(phi), noise * z}));
  }
  // The spacing as the normal estimate measures it (the median nearest-neighbour distance).
  const double spacing = estimate_point_spacing(points);
  const detail::NeighbourGrid surface(points, detail::cell_for_neighbours(spacing, 16));
  const detail::NeighbourGrid suited = detail::grid_for_neighbours(points, spacing, 16, 1);
  // Rebuilt: another cell size gives another order.
  EXPECT_FALSE(std::equal(surface.order().begin(), surface.order().end(), suited.order().begin()));
  detail::NeighbourGrid::Scratch scratch;
  std::uint32_t indices[16];
  float d2[16];
  for (std::size_t j = 0; j < suited.size(); j += 5) {
    const std::uint32_t i = suited.order()[j];
    ASSERT_EQ(suited.nearest(j, 16, indices, d2, scratch), 16u);
    const Neighbours expected = brute_force(points, points[i], 16);
    ASSERT_TRUE(std::equal(indices, indices + 16, expected.indices.begin())) << "point " << i;
  }
}

TEST(NeighbourGrid, IsTheSameGridOnAnyNumberOfThreads) {
  std::uint64_t state = 11;
  std::vector<Vec3f> points;
  for (int i = 0; i < 300000; ++i) points.push_back(to_float(Vec3d{uniform(state), uniform(state), 0.05 * uniform(state)}));
  for (int i = 0; i < 1000; ++i) points.push_back(points[static_cast<std::size_t>(i) * 13]);  // duplicates: ties in the sort
  const detail::NeighbourGrid one(points, 0.004, 1), two(points, 0.004, 2);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_TRUE(std::equal(one.order().begin(), one.order().end(), two.order().begin()));
  detail::NeighbourGrid::Scratch s1, s2;
  std::uint32_t i1[16], i2[16];
  float d1[16], d2[16];
  for (std::size_t j = 0; j < one.size(); j += 997) {
    ASSERT_EQ(one.nearest(j, 16, i1, d1, s1), two.nearest(j, 16, i2, d2, s2));
    EXPECT_TRUE(std::equal(i1, i1 + 16, i2));
  }
}

TEST(NeighbourGrid, KAboveTheCloudSizeGivesEveryPointAndQueriesAnywhereAreExact) {
  const std::vector<Vec3f> few = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 3}, {5, 5, 5}};
  expect_exact(few, 0.1, 16);
  std::uint64_t state = 3;
  std::vector<Vec3f> points;
  for (int i = 0; i < 2000; ++i) points.push_back(to_float(Vec3d{uniform(state), uniform(state), 0.1 * uniform(state)}));
  const detail::NeighbourGrid grid(points, 0.05);
  detail::NeighbourGrid::Scratch scratch;
  std::vector<std::uint32_t> indices(10);
  std::vector<float> d2(10);
  for (const Vec3f q : {Vec3f{0.5f, 0.5f, 0.05f}, Vec3f{-3, 2, 1}, Vec3f{0.99f, 0.01f, 0.5f}}) {
    const std::size_t found = grid.nearest_to(q, 10, indices.data(), d2.data(), scratch);
    const Neighbours expected = brute_force(points, q, 10);
    ASSERT_EQ(found, 10u);
    EXPECT_EQ(indices, expected.indices);
  }
  EXPECT_EQ(grid.nearest_to({std::numeric_limits<float>::quiet_NaN(), 0, 0}, 10, indices.data(), d2.data(), scratch), 0u);
}

}  // namespace
}  // namespace pointvis
