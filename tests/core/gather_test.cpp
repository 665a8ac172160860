// detail::gathered (core/gather.h): to[j] = from[order[j]], whatever the order, the length or the
// thread count.
#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "core/gather.h"
#include "pointvis/point_cloud.h"

namespace pointvis::detail {
namespace {

TEST(Gathered, IsTheArrayThroughTheOrder) {
  // A shuffle of 2 * 10^6 entries (above the prefault and the parallel split), a subset with
  // repeats, one entry and none; on one thread and on several.
  constexpr std::size_t n = 2'000'000;
  std::vector<Vec3f> from(n);
  for (std::size_t i = 0; i < n; ++i) from[i] = {static_cast<float>(i), static_cast<float>(2 * i), -static_cast<float>(i)};
  std::vector<std::uint32_t> shuffle(n);
  std::iota(shuffle.begin(), shuffle.end(), 0u);
  std::shuffle(shuffle.begin(), shuffle.end(), std::mt19937(5));
  const std::vector<std::uint32_t> subset = {7, 7, 0, static_cast<std::uint32_t>(n - 1), 12345};
  for (const int threads : {1, 2, 0}) {
    SCOPED_TRACE("threads = " + std::to_string(threads));
    for (const std::vector<std::uint32_t>& order : {shuffle, subset, std::vector<std::uint32_t>{3}, std::vector<std::uint32_t>{}}) {
      const std::vector<Vec3f> to = gathered(from, order, threads);
      ASSERT_EQ(to.size(), order.size());
      for (std::size_t j = 0; j < order.size(); ++j) {
        ASSERT_EQ(to[j].x, from[order[j]].x) << "entry " << j;
        ASSERT_EQ(to[j].y, from[order[j]].y) << "entry " << j;
        ASSERT_EQ(to[j].z, from[order[j]].z) << "entry " << j;
      }
    }
  }
}

}  // namespace
}  // namespace pointvis::detail
