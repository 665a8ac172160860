// estimate_normal_field's requests (normal_field.h): the sample fitted first changes nothing in
// the field where the estimate goes on, and holds just the sample where it stops; the neighbour
// lists from the fit's own queries are the brute-force nearest, however many are asked for.
#include "normals/normal_field.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

namespace pointvis {
namespace {

// The test support's random sphere, noise `sigma` along each axis (uniform in [-sigma, sigma]:
// enough to make the finest neighbourhoods blobs where sigma spans several spacings).
std::vector<Vec3f> noisy_sphere(std::size_t n, float sigma, std::uint64_t seed) {
  std::vector<Vec3f> points = test::random_sphere({0, 0, 0}, 1, n, seed).positions;
  std::mt19937_64 random(seed + 1);
  std::uniform_real_distribution<float> noise(-sigma, sigma);
  for (Vec3f& p : points) p = p + Vec3f{noise(random), noise(random), noise(random)};
  return points;
}

NormalSettings unoriented() {
  NormalSettings s;
  s.orientation = NormalOrientation::none;
  s.threads = 2;
  return s;
}

std::size_t positive(const std::vector<float>& values) {
  return static_cast<std::size_t>(std::count_if(values.begin(), values.end(), [](float v) { return v > 0; }));
}

TEST(NormalField, ASampleFittedFirstLeavesTheFieldAsOnePassMakesIt) {
  const std::vector<Vec3f> points = noisy_sphere(60000, 0.01f, 3);
  ASSERT_EQ(detail::sample_step(points.size()), 7u);
  detail::FieldRequest plain;
  plain.graph = true;
  plain.layers = true;
  detail::FieldRequest sampled = plain;
  std::size_t seen = 0, calls = 0;
  sampled.go_on_after_sample = [&](const NormalEstimate& sample) {
    ++calls;
    seen = positive(sample.spacing);
    return true;
  };
  const detail::NormalField one = detail::estimate_normal_field(points, unoriented(), {}, plain);
  const detail::NormalField two = detail::estimate_normal_field(points, unoriented(), {}, sampled);
  EXPECT_EQ(calls, 1u);
  // Runs of 32 points in every 7 x 32 of the grid's order: 267 whole periods and a last run.
  EXPECT_EQ(seen, 60000 / 224 * 32 + std::min<std::size_t>(60000 % 224, 32));
  EXPECT_EQ(one.estimate.normals, two.estimate.normals);
  EXPECT_EQ(one.estimate.thickness, two.estimate.thickness);
  EXPECT_EQ(one.estimate.spacing, two.estimate.spacing);
  EXPECT_EQ(one.estimate.degenerate, two.estimate.degenerate);
  EXPECT_EQ(one.graph, two.graph);
  EXPECT_EQ(one.layer_thickness, two.layer_thickness);
  EXPECT_EQ(positive(two.estimate.spacing), points.size());
}

TEST(NormalField, ASampleThatStopsTheEstimateIsAllTheFieldHolds) {
  const std::vector<Vec3f> points = noisy_sphere(60000, 0.01f, 5);
  detail::FieldRequest request;
  request.graph = true;
  request.layers = true;
  request.neighbours = 20;
  request.go_on_after_sample = [](const NormalEstimate&) { return false; };
  const detail::NormalField field = detail::estimate_normal_field(points, unoriented(), {}, request);
  const detail::NormalField full = detail::estimate_normal_field(points, unoriented(), {}, {});
  EXPECT_EQ(positive(field.estimate.spacing), 60000 / 224 * 32 + std::min<std::size_t>(60000 % 224, 32));
  EXPECT_TRUE(field.graph.empty());
  EXPECT_TRUE(field.layer_thickness.empty());
  EXPECT_TRUE(field.neighbours.empty());
  // The sample's points hold what the whole estimate gives them.
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (field.estimate.spacing[i] == 0) continue;
    ASSERT_EQ(field.estimate.spacing[i], full.estimate.spacing[i]) << i;
    ASSERT_EQ(field.estimate.thickness[i], full.estimate.thickness[i]) << i;
    ASSERT_EQ(field.estimate.normals[i], full.estimate.normals[i]) << i;
  }
}

// Ascending by (squared distance, index), the point itself among them, as the grid answers.
std::vector<std::uint32_t> brute_force(const std::vector<Vec3f>& points, std::size_t i, std::size_t m) {
  std::vector<std::pair<float, std::uint32_t>> all;
  for (std::uint32_t j = 0; j < points.size(); ++j) {
    if (!is_finite(points[j])) continue;
    const float dx = points[j].x - points[i].x, dy = points[j].y - points[i].y, dz = points[j].z - points[i].z;
    all.push_back({(dx * dx + dy * dy) + dz * dz, j});
  }
  const std::size_t kept = std::min(m, all.size());
  std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(kept), all.end());
  std::vector<std::uint32_t> out;
  for (std::size_t r = 0; r < m; ++r) out.push_back(r < all.size() ? all[r].second : static_cast<std::uint32_t>(i));
  return out;
}

TEST(NormalField, NeighbourListsAreTheBruteForceNearestAndLeaveTheFitAlone) {
  std::vector<Vec3f> points = noisy_sphere(3000, 0.002f, 9);
  points[100] = points[7];  // a duplicate: ties go to the lower index
  points[200] = {std::numeric_limits<float>::quiet_NaN(), 0, 0};
  const detail::NormalField fit_only = detail::estimate_normal_field(points, unoriented(), {}, {});
  for (const std::size_t m : {std::size_t{8}, std::size_t{32}}) {
    detail::FieldRequest request;
    request.neighbours = m;
    const detail::NormalField field = detail::estimate_normal_field(points, unoriented(), {}, request);
    ASSERT_EQ(field.neighbours.size(), points.size() * m);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const std::vector<std::uint32_t> got(field.neighbours.begin() + static_cast<std::ptrdiff_t>(i * m),
                                           field.neighbours.begin() + static_cast<std::ptrdiff_t>((i + 1) * m));
      const std::vector<std::uint32_t> expected =
          is_finite(points[i]) ? brute_force(points, i, m) : std::vector<std::uint32_t>(m, static_cast<std::uint32_t>(i));
      ASSERT_EQ(got, expected) << "point " << i << ", " << m << " neighbours";
    }
    EXPECT_EQ(field.estimate.normals, fit_only.estimate.normals) << m;
    EXPECT_EQ(field.estimate.thickness, fit_only.estimate.thickness) << m;
  }
}

TEST(NormalField, ACloudSmallerThanTheListsFillsThemWithThePointItself) {
  const std::vector<Vec3f> points = noisy_sphere(10, 0.0f, 11);
  detail::FieldRequest request;
  request.neighbours = 16;
  const detail::NormalField field = detail::estimate_normal_field(points, unoriented(), {}, request);
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t m = 10; m < 16; ++m) EXPECT_EQ(field.neighbours[i * 16 + m], i);
  EXPECT_EQ(std::vector<std::uint32_t>(field.neighbours.begin(), field.neighbours.begin() + 10), brute_force(points, 0, 10));
}

}  // namespace
}  // namespace pointvis
