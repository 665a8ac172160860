// progressive_order: a permutation whose levels are strided subsets of the Morton order.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "pointvis/viewer.h"
#include "test_support.h"

namespace pointvis {
namespace {

TEST(ProgressiveOrder, LevelsAreStridesOfTheMortonOrderCoarseFirst) {
  const PointCloud cloud = test::random_sphere({0, 0, 0}, 1, 10000, 5);
  const std::vector<std::uint32_t> morton = spatial_order(cloud.positions);
  const ProgressiveOrder p = progressive_order(cloud.positions, 1000);
  // 10000 / 2^4 = 625 <= 1000 < 1250 = 10000 / 2^3: stride 16, levels 0..4.
  ASSERT_EQ(p.level_begin.size(), 6u);
  ASSERT_EQ(p.order.size(), cloud.size());
  std::vector<std::uint32_t> sorted = p.order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i) << "not a permutation";

  // The first m levels are exactly every (16 / 2^(m-1))-th point of the Morton order, in order.
  for (std::size_t m = 1; m <= 5; ++m) {
    const std::size_t stride = std::size_t{16} >> (m - 1);
    std::vector<std::uint32_t> expected;
    for (std::size_t i = 0; i < morton.size(); i += stride) expected.push_back(morton[i]);
    std::vector<std::uint32_t> prefix(p.order.begin(), p.order.begin() + static_cast<std::ptrdiff_t>(p.level_begin[m]));
    std::vector<std::uint32_t> rank_of(cloud.size());
    for (std::size_t i = 0; i < morton.size(); ++i) rank_of[morton[i]] = static_cast<std::uint32_t>(i);
    std::sort(prefix.begin(), prefix.end(), [&](std::uint32_t a, std::uint32_t b) { return rank_of[a] < rank_of[b]; });
    EXPECT_EQ(prefix, expected) << "levels 0.." << m - 1;
  }
  // Within a level the Morton order is kept (what keeps the visibility passes cache friendly).
  std::vector<std::uint32_t> rank_of(cloud.size());
  for (std::size_t i = 0; i < morton.size(); ++i) rank_of[morton[i]] = static_cast<std::uint32_t>(i);
  for (std::size_t l = 0; l + 1 < p.level_begin.size(); ++l)
    for (std::size_t j = p.level_begin[l] + 1; j < p.level_begin[l + 1]; ++j)
      ASSERT_LT(rank_of[p.order[j - 1]], rank_of[p.order[j]]) << "level " << l;
  EXPECT_EQ(p.level_begin[1], 625u);
}

TEST(ProgressiveOrder, SmallCloudsAreOneLevelAndEmptyIsNone) {
  const PointCloud cloud = test::random_sphere({0, 0, 0}, 1, 3, 1);
  const ProgressiveOrder p = progressive_order(cloud.positions, 65536);
  EXPECT_EQ(p.level_begin, (std::vector<std::size_t>{0, 3}));
  const ProgressiveOrder none = progressive_order({}, 10);
  EXPECT_TRUE(none.order.empty());
  EXPECT_EQ(none.level_begin, (std::vector<std::size_t>{0}));
  EXPECT_THROW(progressive_order(cloud.positions, 0), Error);
}

}  // namespace
}  // namespace pointvis
