// huge_pages.h: the room reserve_huge asks for, and that the advice leaves a vector whole.
#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
#include <vector>

#include "core/huge_pages.h"
#include "pointvis/point_cloud.h"

namespace pointvis::detail {
namespace {

constexpr std::size_t kHuge = std::size_t{2} << 20;

TEST(HugePages, CapacityMakesGlibcsMappingWholeHugePages) {
  EXPECT_EQ(huge_capacity<float>(1000), 1000u) << "below 1 MiB: as asked";
  EXPECT_EQ(huge_capacity<std::uint8_t>((std::size_t{1} << 20) - 1), (std::size_t{1} << 20) - 1);
  for (const std::size_t n : {std::size_t{300000}, std::size_t{1000000}, std::size_t{3145721}, std::size_t{10000019}}) {
    SCOPED_TRACE(n);
    const std::size_t floats = huge_capacity<float>(n);
    EXPECT_GE(floats, n);
    EXPECT_LT((floats - n) * sizeof(float), kHuge) << "at most one huge page more";
    // The request plus glibc's 32 bytes of chunk header and rounding: a whole number of huge pages.
    EXPECT_EQ((floats * sizeof(float) + 32) % kHuge, 0u);
    // 12-byte entries do not divide a huge page: as many as the mapping of whole huge pages holds.
    const std::size_t triples = huge_capacity<Vec3f>(n);
    const std::size_t mapped = (n * sizeof(Vec3f) + 32 + kHuge - 1) / kHuge * kHuge;
    EXPECT_GE(triples, n);
    EXPECT_LE(triples * sizeof(Vec3f) + 32, mapped);
    EXPECT_GT(triples * sizeof(Vec3f) + 32 + sizeof(Vec3f), mapped);
  }
}

// The advice (and the collapse of the first huge page) changes how memory is backed, never what it
// holds: what was written before reserve_huge's advice on a vector is still there after it, and the
// whole vector can be written and read back.
TEST(HugePages, AdvisedVectorsKeepTheirContents) {
  std::vector<std::uint32_t> v;
  reserve_huge(v, 3000000);
  ASSERT_GE(v.capacity(), 3000000u);
  v.resize(3000000);
  std::iota(v.begin(), v.end(), 5u);
  advise_huge_pages(v.data(), v.size() * sizeof(v[0]));  // again, on touched memory
  for (std::size_t i = 0; i < v.size(); i += 997) ASSERT_EQ(v[i], 5 + i);
  EXPECT_EQ(v.back(), 5 + (v.size() - 1));
  std::vector<float> w;
  assign_huge(w, 2000000, 1.5f);
  EXPECT_EQ(w.size(), 2000000u);
  for (std::size_t i = 0; i < w.size(); i += 1009) ASSERT_EQ(w[i], 1.5f);
}

}  // namespace
}  // namespace pointvis::detail
