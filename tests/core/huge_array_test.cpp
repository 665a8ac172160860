// HugeArray (core/huge_array.h): the scratch array behind compute_visible_mask's buffers.
#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
#include <utility>

#include "core/huge_array.h"

namespace pointvis::detail {
namespace {

TEST(HugeArray, KeepsItsStorageWhenAskedForLessAndReplacesItForMore) {
  HugeArray<std::uint32_t> a;
  EXPECT_EQ(a.size(), 0u);
  EXPECT_EQ(a.bytes_held(), 0u);
  a.assign(1000, 7u);
  EXPECT_EQ(a.size(), 1000u);
  for (std::uint32_t x : a) EXPECT_EQ(x, 7u);
  const std::uint32_t* before = a.data();
  a.resize_for_overwrite(10);
  EXPECT_EQ(a.size(), 10u);
  EXPECT_EQ(a.data(), before) << "less than held: same storage";
  EXPECT_EQ(a.bytes_held(), 1000 * sizeof(std::uint32_t));
  a.resize_for_overwrite(5000);
  EXPECT_EQ(a.size(), 5000u);
  EXPECT_EQ(a.bytes_held(), 5000 * sizeof(std::uint32_t));
  a.clear();
  EXPECT_EQ(a.size(), 0u);
  EXPECT_EQ(a.data(), nullptr);
}

// A large array (its own mapping on Linux) holds what is written to every entry, starts on a 2 MiB
// boundary there, and moves without copying.
TEST(HugeArray, LargeArraysAreWholeAndMove) {
  HugeArray<std::uint64_t> a;
  const std::size_t n = (std::size_t{5} << 20) / sizeof(std::uint64_t) + 3;  // 5 MiB and a bit
  a.resize_for_overwrite(n);
  std::iota(a.begin(), a.end(), std::uint64_t{11});
#if defined(__linux__)
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a.data()) % (std::uintptr_t{2} << 20), 0u);
#endif
  const std::uint64_t* storage = a.data();
  HugeArray<std::uint64_t> b(std::move(a));
  EXPECT_EQ(a.size(), 0u);
  EXPECT_EQ(b.data(), storage);
  ASSERT_EQ(b.size(), n);
  for (std::size_t i = 0; i < n; i += 4099) EXPECT_EQ(b[i], 11 + i);
  EXPECT_EQ(b[n - 1], 11 + (n - 1));
  HugeArray<std::uint64_t> c;
  c.assign(3, 1);
  c = std::move(b);
  EXPECT_EQ(c.data(), storage);
  EXPECT_EQ(c.size(), n);
}

}  // namespace
}  // namespace pointvis::detail
