// stable_radix_sort against std::stable_sort: the same order, equal keys in input order, across
// segments and on any number of threads.
#include "core/radix_sort.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

namespace pointvis {
namespace {

struct Record {
  std::uint64_t key;
  std::uint32_t order;  // position in the input: equal keys must keep it
};

std::vector<Record> random_records(std::size_t n, std::uint64_t seed) {
  std::vector<Record> records(n);
  std::uint64_t state = seed;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    records[i] = {z, static_cast<std::uint32_t>(i)};
  }
  return records;
}

void expect_stable_order(std::size_t n, int key_bits, std::size_t segment_size, int threads) {
  const std::vector<Record> input = random_records(n, 42 + static_cast<std::uint64_t>(key_bits));
  // Bits above key_bits are noise the sort must ignore: the key masks them off.
  const std::uint64_t mask = key_bits >= 64 ? ~0ull : (std::uint64_t{1} << key_bits) - 1;
  const auto key_of = [mask](const Record& r) { return r.key & mask; };
  std::vector<std::span<const Record>> segments;
  for (std::size_t at = 0; at < n; at += segment_size)
    segments.push_back(std::span<const Record>(input).subspan(at, std::min(segment_size, n - at)));
  const detail::HugeArray<Record> sorted = detail::stable_radix_sort<Record>(segments, key_of, key_bits, threads);
  std::vector<Record> expected = input;
  std::stable_sort(expected.begin(), expected.end(), [&](const Record& a, const Record& b) { return key_of(a) < key_of(b); });
  ASSERT_EQ(sorted.size(), expected.size());
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(sorted[i].order, expected[i].order) << "record " << i << " of " << n << ", " << key_bits << " key bits";
  }
}

TEST(StableRadixSort, MatchesStableSortForEveryKeyWidth) {
  for (int bits : {0, 1, 5, 11, 12, 27, 31, 64}) expect_stable_order(50000, bits, 50000, 1);
}

TEST(StableRadixSort, SegmentsAreOneInputInOrderOnAnyNumberOfThreads) {
  for (int threads : {1, 2, 3}) {
    expect_stable_order(300000, 20, 70001, threads);  // runs cross segment ends
    expect_stable_order(1000, 31, 7, threads);         // segments shorter than a run
  }
  expect_stable_order(0, 31, 1, 2);
}

// Keys whose high digits every record shares (edge weights near 1): those passes are skipped,
// and the order is still the stable one.
TEST(StableRadixSort, DigitsEveryRecordSharesChangeNothing) {
  std::vector<Record> input = random_records(40000, 5);
  for (Record& r : input) r.key = (r.key & 0x3FF) | (std::uint64_t{0x5A5} << 20);  // bits 20-30 fixed
  const auto key_of = [](const Record& r) { return r.key; };
  const std::span<const Record> all(input);
  const detail::HugeArray<Record> sorted = detail::stable_radix_sort<Record>({&all, 1}, key_of, 31, 2);
  std::vector<Record> expected = input;
  std::stable_sort(expected.begin(), expected.end(), [](const Record& a, const Record& b) { return a.key < b.key; });
  ASSERT_EQ(sorted.size(), expected.size());
  for (std::size_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i].order, expected[i].order) << i;
}

// The storage the segments lie in, handed over, is freed once the first pass has moved them
// (so that the second buffer can take its pages), whether one pass runs or several; the order is
// the stable one.
TEST(StableRadixSort, TheInputsStorageIsFreedAndTheOrderKept) {
  for (const int bits : {5, 31}) {
    const std::vector<Record> input = random_records(100000, 11);
    detail::HugeArray<Record> storage;
    storage.resize_for_overwrite(input.size() + 100);
    std::copy(input.begin(), input.end(), storage.begin());
    // Two segments with a gap between them, as propagate_signs leaves them.
    const std::vector<std::span<const Record>> segments = {{storage.data(), 60000},
                                                           {storage.data() + 60100, input.size() - 60000}};
    std::copy(input.begin() + 60000, input.end(), storage.begin() + 60100);
    const std::uint64_t mask = (std::uint64_t{1} << bits) - 1;
    const auto key_of = [mask](const Record& r) { return r.key & mask; };
    const detail::HugeArray<Record> sorted = detail::stable_radix_sort<Record>(segments, key_of, bits, 2, &storage);
    EXPECT_TRUE(storage.empty());
    EXPECT_EQ(storage.bytes_held(), 0u);
    std::vector<Record> expected = input;
    std::stable_sort(expected.begin(), expected.end(), [&](const Record& a, const Record& b) { return key_of(a) < key_of(b); });
    ASSERT_EQ(sorted.size(), expected.size());
    for (std::size_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i].order, expected[i].order) << bits << " bits, " << i;
  }
}

}  // namespace
}  // namespace pointvis
