// prefault_for_writing faults pages in without changing what they hold; resize_huge_prefaulted is
// a resize.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include <sys/mman.h>
#include <unistd.h>

#include "core/huge_array.h"
#include "core/prefault.h"

namespace pointvis::detail {
namespace {

TEST(Prefault, LeavesWrittenBytesAsTheyAreAndUnwrittenOnesWritable) {
  // Half of a fresh 12 MiB array written (a pattern), then the whole of it and a range that
  // starts and ends inside pages faulted in: the written half reads back unchanged, and the
  // unwritten half takes writes afterwards.
  constexpr std::size_t n = (std::size_t{12} << 20) / sizeof(std::uint32_t);
  HugeArray<std::uint32_t> a;
  a.resize_for_overwrite(n);
  std::iota(a.begin(), a.begin() + n / 2, 7u);
  prefault_for_writing({{a.data(), n * sizeof(std::uint32_t)}, {a.data() + 3, (n - 10) * sizeof(std::uint32_t)}}, 2);
  for (std::size_t i = 0; i < n / 2; ++i) ASSERT_EQ(a[i], 7u + i) << "entry " << i;
  std::iota(a.begin() + n / 2, a.end(), 1u);
  for (std::size_t i = n / 2; i < n; ++i) ASSERT_EQ(a[i], 1u + (i - n / 2)) << "entry " << i;
}

// How many of the 4 KiB pages of [data, data + bytes) (page-aligned) are resident.
std::size_t resident_pages(const void* data, std::size_t bytes) {
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  std::vector<unsigned char> in(bytes / page);
  EXPECT_EQ(mincore(const_cast<void*>(data), bytes, in.data()), 0);
  return static_cast<std::size_t>(std::count_if(in.begin(), in.end(), [](unsigned char c) { return (c & 1) != 0; }));
}

TEST(Prefault, FaultsEveryPageOfAFreshArrayIn) {
  // HugeArray's storage is a fresh mapping of its own: nothing of it is resident before a write.
  constexpr std::size_t bytes = std::size_t{8} << 20;
  HugeArray<std::uint8_t> a;
  a.resize_for_overwrite(bytes);
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  ASSERT_EQ(resident_pages(a.data(), bytes), 0u);
  prefault_for_writing({{a.data(), bytes}}, 2);
  EXPECT_EQ(resident_pages(a.data(), bytes), bytes / page);
}

TEST(Prefault, SmallNullAndOneThreadRangesAreLeftAlone) {
  std::vector<std::uint8_t> small(1000, 5);
  prefault_for_writing({{small.data(), small.size()}, {nullptr, std::size_t{64} << 20}});
  EXPECT_EQ(small, std::vector<std::uint8_t>(1000, 5));
  constexpr std::size_t bytes = std::size_t{8} << 20;
  HugeArray<std::uint8_t> a;
  a.resize_for_overwrite(bytes);
  prefault_for_writing({{a.data(), bytes}}, 1);
  EXPECT_EQ(resident_pages(a.data(), bytes), 0u) << "one thread: left to the first write";
}

TEST(Prefault, ResizeHugePrefaultedIsAResize) {
  std::vector<float> v;
  resize_huge_prefaulted(v, std::size_t{3} << 20);  // 12 MiB
  ASSERT_EQ(v.size(), std::size_t{3} << 20);
  EXPECT_TRUE(std::all_of(v.begin(), v.end(), [](float x) { return x == 0.0f; }));
  std::vector<int> tiny;
  resize_huge_prefaulted(tiny, 3);
  EXPECT_EQ(tiny, std::vector<int>(3, 0));
}

}  // namespace
}  // namespace pointvis::detail
