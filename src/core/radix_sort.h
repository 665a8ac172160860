// Internal: a stable least-significant-digit radix sort on the threads, for the large arrays of
// records the normal estimate sorts by an integer key (the neighbour grid's Morton codes, the sign
// propagation's edge weights). Hand-written: std::sort and TBB's parallel_sort compare, and are
// not stable; these arrays only need their key's few significant bits, a few linear passes.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/huge_array.h"
#include "core/parallel_for.h"

namespace pointvis::detail {

/// The records of `segments`, taken in order one after the other, sorted by the low `key_bits`
/// bits of key_of(record) (a std::uint64_t), equal keys keeping that order. Passes of at most 11
/// bits (2048 counters a run: they stay in the first-level cache), each on `threads` threads over
/// runs of the input in order: every run counts its digits, the counts give each run its place in
/// every bucket, and each run moves its records there, so the result is the serial one whatever
/// the threads. Where `input` is given, it holds the segments' storage and is cleared once the
/// first pass has moved them, before the second buffer is taken: the freed pages are then the
/// ones the kernel hands back, not fresh ones (on a VM, each fresh page is a trap to the
/// hypervisor, about 3.8 ms per MB on this project's 2-core machine; docs/performance.md).
template <class Record, class KeyOf>
HugeArray<Record> stable_radix_sort(std::span<const std::span<const Record>> segments, const KeyOf& key_of,
                                      int key_bits, int threads, HugeArray<Record>* input = nullptr) {
  constexpr int kMaxDigitBits = 11;
  constexpr std::size_t kRun = std::size_t{1} << 16;
  std::size_t total = 0;
  for (const std::span<const Record> segment : segments) total += segment.size();
  // Uninitialised: every pass writes each record once, and the first touch of a fresh page, which
  // on a VM is a trap to the hypervisor, falls to the threads that write it.
  HugeArray<Record> sorted, buffer;
  sorted.resize_for_overwrite(total);
  std::vector<std::span<const Record>> runs;
  for (const std::span<const Record> segment : segments)
    for (std::size_t at = 0; at < segment.size(); at += kRun)
      runs.push_back(segment.subspan(at, std::min(kRun, segment.size() - at)));
  const int passes = std::max(1, (key_bits + kMaxDigitBits - 1) / kMaxDigitBits);
  std::vector<std::size_t> counts;
  for (int pass = 0, shift = 0; pass < passes; ++pass) {
    // The bits left, shared evenly by the passes left.
    const int bits = (key_bits - shift + (passes - pass) - 1) / (passes - pass);
    const std::uint64_t mask = (std::uint64_t{1} << bits) - 1;
    const std::size_t buckets = std::size_t{1} << bits;
    const auto digit = [&](const Record& r) { return static_cast<std::size_t>((key_of(r) >> shift) & mask); };
    counts.assign(runs.size() * buckets, 0);
    parallel_ranges(runs.size(), threads, 1, [&](std::size_t first, std::size_t last) {
      for (std::size_t r = first; r < last; ++r)
        for (const Record& record : runs[r]) ++counts[r * buckets + digit(record)];
    });
    // A digit every record shares (the high bits of weights near 1, of codes in a corner) moves
    // nothing: past the first pass, which gathers the segments, it is skipped. Measured on the
    // 3.5 million edges of 10^6 points (2 threads): 169 ms for 3 passes, 31-37 ms for the 2 left;
    // with 8-bit digits, 3 passes of 4 left, 125-170 ms.
    if (pass > 0 && total > 0) {
      const std::size_t d = digit(sorted[0]);
      std::size_t with_d = 0;
      for (std::size_t r = 0; r < runs.size(); ++r) with_d += counts[r * buckets + d];
      if (with_d == total) {
        shift += bits;
        continue;
      }
    }
    // Bucket by bucket, run by run: where each run's first record of each digit goes.
    std::size_t at = 0;
    for (std::size_t d = 0; d < buckets; ++d)
      for (std::size_t r = 0; r < runs.size(); ++r) {
        const std::size_t here = counts[r * buckets + d];
        counts[r * buckets + d] = at;
        at += here;
      }
    if (pass > 0 && buffer.empty()) buffer.resize_for_overwrite(total);
    Record* out = pass == 0 ? sorted.data() : buffer.data();
    parallel_ranges(runs.size(), threads, 1, [&](std::size_t first, std::size_t last) {
      for (std::size_t r = first; r < last; ++r) {
        std::size_t* place = &counts[r * buckets];
        for (const Record& record : runs[r]) out[place[digit(record)]++] = record;
      }
    });
    if (pass > 0) std::swap(sorted, buffer);
    if (input != nullptr) input->clear();
    shift += bits;
    runs.clear();
    for (std::size_t r = 0; r < total; r += kRun)
      runs.push_back(std::span<const Record>(sorted.data() + r, std::min(kRun, total - r)));
  }
  return sorted;
}

}  // namespace pointvis::detail
