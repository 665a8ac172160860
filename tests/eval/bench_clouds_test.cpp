// Noise, non-uniform subsets and the standard operators of the benchmark.
#include "pointvis/bench.h"
#include "pointvis/eval.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pointvis/error.h"
#include "test_support.h"

namespace pointvis {
namespace {

TEST(EvalClouds, NoiseHasTheRequestedSpreadAndIsDeterministic) {
  const std::size_t n = 100000;
  std::vector<Vec3f> a(n, Vec3f{1, 2, 3}), b = a, c = a;
  const double sigma = 0.01;
  add_position_noise(a, sigma, 5);
  add_position_noise(b, sigma, 5);
  add_position_noise(c, sigma, 6);
  EXPECT_EQ(a[123].x, b[123].x);
  EXPECT_NE(a[123].x, c[123].x);
  double sum = 0, sum_squares = 0;
  for (const Vec3f& p : a)
    for (double d : {p.x - 1.0, p.y - 2.0, p.z - 3.0}) {
      sum += d;
      sum_squares += d * d;
    }
  const double count = 3.0 * n;
  // The mean of 3e5 normals of sigma 0.01 is within 4 sigma / sqrt(3e5) = 7.3e-5 of 0; their
  // standard deviation within 2 % of sigma (its own relative error is 1 / sqrt(2 * 3e5) = 0.13 %).
  EXPECT_NEAR(sum / count, 0, 7.3e-5);
  EXPECT_NEAR(std::sqrt(sum_squares / count), sigma, 0.02 * sigma);
  // Point i moves the same whatever the cloud's size.
  std::vector<Vec3f> short_cloud(10, Vec3f{1, 2, 3});
  add_position_noise(short_cloud, sigma, 5);
  EXPECT_EQ(short_cloud[7].y, a[7].y);
  std::vector<Vec3f> unchanged(3, Vec3f{1, 2, 3});
  add_position_noise(unchanged, 0, 5);
  EXPECT_EQ(unchanged[1], (Vec3f{1, 2, 3}));
  EXPECT_THROW(add_position_noise(unchanged, -1, 5), Error);
}

TEST(EvalClouds, NonuniformSubsetKeepsOneHalfAndATenthOfTheOther) {
  // 200 x 500 grid over x in [0, 1]: the centre is x = 0.5; 100 columns lie below it.
  PointCloud grid = test::grid_plane(0, 1, 0, 1, 0, 200, 500);
  const auto kept = nonuniform_subset(grid.positions, 0.1, 9);
  std::size_t low = 0, high = 0;
  for (std::uint32_t i : kept) (grid.positions[i].x < 0.5f ? low : high) += 1;
  EXPECT_EQ(low, 100u * 500u);
  // 50000 Bernoulli(0.1) draws: mean 5000, standard deviation 67; 5 standard deviations is 335.
  EXPECT_NEAR(static_cast<double>(high), 5000, 335);
  EXPECT_TRUE(std::is_sorted(kept.begin(), kept.end()));
  EXPECT_EQ(kept, nonuniform_subset(grid.positions, 0.1, 9));
  EXPECT_EQ(nonuniform_subset(grid.positions, 1, 9).size(), grid.size());
  EXPECT_THROW(nonuniform_subset(grid.positions, 1.5, 9), Error);

  PointCloud cloud = test::grid_plane(0, 1, 0, 1, 0, 3, 1);
  cloud.extra.push_back({"intensity", ScalarType::uint8, {7, 8, 9}});
  const std::vector<std::uint32_t> pick{2, 0};
  PointCloud picked = select_points(cloud, pick);
  ASSERT_EQ(picked.size(), 2u);
  EXPECT_EQ(picked.positions[0], cloud.positions[2]);
  EXPECT_EQ(picked.normals.size(), 2u);
  EXPECT_EQ(picked.extra[0].values, (std::vector<double>{9, 7}));
}

TEST(EvalClouds, StandardOperatorsAreThePaperOursThePaperWithoutItsWindowAndInView) {
  const auto ops = standard_operators(12);
  ASSERT_EQ(ops.size(), 4u);
  EXPECT_EQ(ops[0].name, "paper");
  EXPECT_EQ(ops[0].settings.mode, VisibilityMode::pixel);
  EXPECT_TRUE(ops[0].settings.stages.window);
  EXPECT_EQ(ops[0].settings.window.k, 12);
  EXPECT_EQ(ops[1].name, "ours");
  EXPECT_EQ(ops[1].settings.mode, VisibilityMode::surface);
  EXPECT_TRUE(ops[1].estimates_missing_normals);
  EXPECT_FALSE(ops[0].estimates_missing_normals || ops[2].estimates_missing_normals);
  EXPECT_EQ(ops[2].name, "paper-cull-depth");
  EXPECT_TRUE(ops[2].settings.stages.back_points && ops[2].settings.stages.depth);
  EXPECT_FALSE(ops[2].settings.stages.window);
  EXPECT_EQ(ops[3].name, "in-view");
  EXPECT_FALSE(ops[3].settings.stages.back_points || ops[3].settings.stages.depth || ops[3].settings.stages.window);
}

}  // namespace
}  // namespace pointvis
