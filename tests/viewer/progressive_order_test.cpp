// progressive_order: a permutation whose first level is a stride of the file and whose other levels
// are strided subsets of the Morton order of the rest.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "pointvis/viewer.h"
#include "test_support.h"

namespace pointvis {
namespace {

TEST(ProgressiveOrder, FirstLevelIsAFileStrideThenStridesOfTheRestsMortonOrder) {
  const PointCloud cloud = test::random_sphere({0, 0, 0}, 1, 10000, 5);
  const ProgressiveOrder p = progressive_order(cloud.positions, 1000);
  ASSERT_EQ(p.order.size(), cloud.size());
  std::vector<std::uint32_t> sorted = p.order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i) << "not a permutation";

  // Level 0: every 10th point of the file (ceil(10000 / 1000) = 10), 1000 of them, in their own
  // Morton order; progressive_first_level alone gives the same.
  ASSERT_GE(p.level_begin.size(), 2u);
  ASSERT_EQ(p.level_begin[1], 1000u);
  const std::vector<std::uint32_t> first = progressive_first_level(cloud.positions, 1000);
  EXPECT_EQ(first, std::vector<std::uint32_t>(p.order.begin(), p.order.begin() + 1000));
  std::vector<Vec3f> every_tenth;
  for (std::size_t i = 0; i < cloud.size(); i += 10) every_tenth.push_back(cloud.positions[i]);
  const std::vector<std::uint32_t> morton_of_tenth = spatial_order(every_tenth);
  for (std::size_t j = 0; j < 1000; ++j) ASSERT_EQ(first[j], 10 * morton_of_tenth[j]) << j;

  // The other 9000 points: in their Morton order S, 9000 / 2^4 = 562.5 <= 1000 < 9000 / 2^3, so
  // stride 16 and levels 1..5; levels 1..m are every (16 / 2^(m-1))-th of S.
  std::vector<std::uint32_t> rest;
  std::vector<Vec3f> rest_positions;
  for (std::uint32_t i = 0; i < cloud.size(); ++i)
    if (i % 10 != 0) {
      rest.push_back(i);
      rest_positions.push_back(cloud.positions[i]);
    }
  std::vector<std::uint32_t> morton = spatial_order(rest_positions);
  for (std::uint32_t& i : morton) i = rest[i];
  ASSERT_EQ(p.level_begin.size(), 7u);
  std::vector<std::uint32_t> rank_of(cloud.size(), 0);
  for (std::size_t i = 0; i < morton.size(); ++i) rank_of[morton[i]] = static_cast<std::uint32_t>(i);
  for (std::size_t m = 1; m <= 5; ++m) {
    const std::size_t stride = std::size_t{16} >> (m - 1);
    std::vector<std::uint32_t> expected;
    for (std::size_t i = 0; i < morton.size(); i += stride) expected.push_back(morton[i]);
    std::vector<std::uint32_t> levels(p.order.begin() + 1000, p.order.begin() + static_cast<std::ptrdiff_t>(p.level_begin[m + 1]));
    std::sort(levels.begin(), levels.end(), [&](std::uint32_t a, std::uint32_t b) { return rank_of[a] < rank_of[b]; });
    EXPECT_EQ(levels, expected) << "levels 1.." << m;
  }
  // Within a level the Morton order is kept (what keeps the visibility passes cache friendly).
  for (std::size_t l = 1; l + 1 < p.level_begin.size(); ++l)
    for (std::size_t j = p.level_begin[l] + 1; j < p.level_begin[l + 1]; ++j)
      ASSERT_LT(rank_of[p.order[j - 1]], rank_of[p.order[j]]) << "level " << l;
  EXPECT_EQ(p.level_begin[2] - p.level_begin[1], 563u);  // ceil(9000 / 16)
}

TEST(ProgressiveOrder, SmallCloudsAreOneLevelAndEmptyIsNone) {
  const PointCloud cloud = test::random_sphere({0, 0, 0}, 1, 3, 1);
  const ProgressiveOrder p = progressive_order(cloud.positions, 65536);
  EXPECT_EQ(p.level_begin, (std::vector<std::size_t>{0, 3}));
  const ProgressiveOrder none = progressive_order({}, 10);
  EXPECT_TRUE(none.order.empty());
  EXPECT_EQ(none.level_begin, (std::vector<std::size_t>{0}));
  EXPECT_THROW(progressive_order(cloud.positions, 0), Error);
  EXPECT_THROW(progressive_first_level(cloud.positions, 0), Error);
  EXPECT_EQ(progressive_first_level(cloud.positions, 65536).size(), 3u);
}

}  // namespace
}  // namespace pointvis
