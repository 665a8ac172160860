// A spacing per point for unevenly sampled clouds with normals (uneven_spacing.h, through
// measure_given_cloud as surface mode asks for it), on scenes whose
// densities are known by construction: random samples of squares, one part several times sparser.
#include "pipeline/uneven_spacing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "pipeline/given_cloud.h"
#include "pointvis/pipeline.h"
#include "test_support.h"
#include "visibility/density_spread.h"

namespace pointvis {
namespace {

// n points drawn evenly at random on the square [x0, x1] x [y0, y1] at depth z, normals +z.
PointCloud random_square(float x0, float x1, float y0, float y1, float z, std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> x(x0, x1), y(y0, y1);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.positions.push_back({x(rng), y(rng), z});
    c.normals.push_back({0, 0, 1});
  }
  return c;
}

// What surface mode measures of the cloud for its density alone (the noise not followed): the
// sampled sparse area and, where uneven, a spacing per point from the 16 nearest.
detail::GivenCloudMeasures uneven_measures(const PointCloud& c, double spacing) {
  return detail::measure_given_cloud(c.positions, c.normals, spacing, {}, true, false, 2);
}

float median(std::vector<float> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

TEST(SpacingsForUnevenDensity, AnEvenlySampledCloudKeepsTheCloudsSpacing) {
  const PointCloud c = random_square(0, 1, 0, 1, 0, 20000, 3);
  const double spacing = estimate_point_spacing(c.positions);
  EXPECT_LT(detail::sampled_sparse_area(c.positions, spacing, 2), 0.01);
  const detail::GivenCloudMeasures m = uneven_measures(c, spacing);
  EXPECT_TRUE(m.spacings.empty());
  EXPECT_LT(m.sparse_area, 0.01);
}

// One half 10x denser than the other (bench/accuracy's bunny-nonuniform): the sparse half's points
// get their own spacing, about sqrt(10) times the cloud's (whose median is the dense half's); the
// dense half keeps the cloud's.
TEST(SpacingsForUnevenDensity, TheSparseHalfOfACloudGetsItsOwnSpacing) {
  const PointCloud dense = random_square(0, 1, 0, 1, 0, 20000, 4), sparser = random_square(1, 2, 0, 1, 0, 2000, 5);
  const PointCloud c = test::concat(dense, sparser);
  const double spacing = estimate_point_spacing(c.positions);
  const detail::GivenCloudMeasures m = uneven_measures(c, spacing);
  const std::vector<float>& own = m.spacings;
  EXPECT_GT(m.sparse_area, 0.4);
  EXPECT_LT(m.sparse_area, 0.6);
  ASSERT_EQ(own.size(), c.size());
  const std::vector<float> of_dense(own.begin(), own.begin() + 20000), of_sparse(own.begin() + 20000, own.end());
  // Held to [spacing, 4 spacing]; the sparse half's about sqrt(10) = 3.2 spacings (its edge
  // points, whose neighbourhoods reach into the dense half, lower).
  EXPECT_GE(*std::min_element(own.begin(), own.end()), static_cast<float>(spacing));
  EXPECT_LE(*std::max_element(own.begin(), own.end()), static_cast<float>(4 * spacing) * 1.0001f);
  EXPECT_LT(median(of_dense), 1.2 * spacing);
  EXPECT_GT(median(of_sparse), 2.6 * spacing);
  EXPECT_LT(median(of_sparse), 3.8 * spacing);
}

// Past 125,000 points the sample counts every stride-th point in a wider neighbourhood: the same
// answers on the same two surfaces at 10^6 points.
TEST(SpacingsForUnevenDensity, TheSparseAreaOfLargeCloudsFromEveryStrideThPoint) {
  const PointCloud even = random_square(0, 2, 0, 1, 0, 1000000, 8);
  EXPECT_LT(detail::sampled_sparse_area(even.positions, estimate_point_spacing(even.positions), 2), 0.01);
  const PointCloud halves = test::concat(random_square(0, 1, 0, 1, 0, 1000000, 9), random_square(1, 2, 0, 1, 0, 100000, 10));
  const double sparse = detail::sampled_sparse_area(halves.positions, estimate_point_spacing(halves.positions), 2);
  EXPECT_GT(sparse, 0.4);
  EXPECT_LT(sparse, 0.6);
}

// The point of it: a sparse opaque sheet in front of a dense wall hides the wall. With the cloud's
// spacing (the wall's, whose points are 96 % of the cloud's) the sheet's splats are too small to
// close it, and the wall shows through its gaps. The sheet is 4 % of the points but 26 % of the
// area: the sample's area weights find it.
TEST(SpacingsForUnevenDensity, ASparseSheetInFrontOfADenseWallHidesTheWall) {
  const PointCloud wall = random_square(-1, 1, -1, 1, 0, 40000, 6);
  const PointCloud sheet = random_square(-0.6f, 0.6f, -0.6f, 0.6f, 0.5f, 1800, 7);  // 10x sparser
  const PointCloud c = test::concat(wall, sheet);
  const Camera camera = test::look_at({0, 0, 3}, {0, 0, 0}, 256, 256);
  auto wall_behind_sheet_seen = [&](bool follows) {
    VisibleMasksSettings s;
    s.visibility.mode = VisibilityMode::surface;
    s.spacing_follows_density = follows;
    std::vector<std::uint8_t> mask;
    const VisibleMasksResult r =
        compute_visible_masks(view(c), {&camera, 1}, s, [&](const VisibleView& v) { mask.assign(v.visible.begin(), v.visible.end()); });
    r.rethrow_if_failed();
    // Wall points well inside the sheet's shadow (the sheet at depth 2.5, the wall at 3: its
    // shadow on the wall is the square of half-side 0.6 x 3 / 2.5 = 0.72).
    std::size_t behind = 0, seen = 0, sheet_seen = 0;
    for (std::size_t i = 0; i < wall.size(); ++i) {
      const Vec3f p = wall.positions[i];
      if (std::max(std::abs(p.x), std::abs(p.y)) > 0.65f) continue;
      ++behind;
      seen += mask[i];
    }
    for (std::size_t i = wall.size(); i < c.size(); ++i) sheet_seen += mask[i];
    EXPECT_GT(static_cast<double>(sheet_seen), 0.97 * static_cast<double>(sheet.size())) << "follows " << follows;
    return static_cast<double>(seen) / static_cast<double>(behind);
  };
  const double with_cloud_spacing = wall_behind_sheet_seen(false), with_own = wall_behind_sheet_seen(true);
  // The sheet's disks with the cloud's spacing (2.8 times smaller than its own) cover about
  // 1 - exp(-2.77 / 2.8^2) = 30 % of it; with its own, 1 - exp(-2.77) = 94 % (a random sample's
  // disks of two spacings; kSurfaceSplatRadius), and the window test takes some of the rest.
  EXPECT_GT(with_cloud_spacing, 0.5);
  EXPECT_LT(with_own, 0.08);
}

}  // namespace
}  // namespace pointvis
