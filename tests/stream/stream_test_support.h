// Helpers for the streaming tests: reading a whole file through the chunked reader, a LAS encoder
// for every point format, and an in-process stand-in for MPI's reductions (threads at a barrier).
#pragma once

#include <algorithm>
#include <array>
#include <barrier>
#include <cstring>
#include <exception>
#include <limits>
#include <stdexcept>
#include <thread>
#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "pointvis/point_stream.h"
#include "pointvis/stream.h"
#include "test_support.h"

namespace pointvis::test {

/// Every point of `path` through PointChunkReader, `chunk` at a time.
inline PointCloud read_in_chunks(const std::string& path, std::size_t chunk, const PointReadOptions& options = {}) {
  PointChunkReader reader(path, options);
  PointCloud cloud;
  PointChunk c;
  while (reader.next(c, chunk)) {
    if (c.first != cloud.size()) throw std::logic_error("chunk out of order");
    cloud.positions.insert(cloud.positions.end(), c.positions.begin(), c.positions.end());
    cloud.normals.insert(cloud.normals.end(), c.normals.begin(), c.normals.end());
  }
  return cloud;
}

/// A LAS file of `format` (0..10) holding these integer coordinates, with scale and offset; the
/// header's bounds are those of the points when `true_bounds`, else zero. Other fields are zero.
struct LasPoints {
  int format = 0;
  Vec3d scale{0.001, 0.001, 0.001};
  Vec3d offset{};
  std::vector<std::array<std::int32_t, 3>> xyz;
  bool true_bounds = true;
};
inline void write_test_las(const std::string& path, const LasPoints& las) {
  // Record lengths of formats 0..10 (ASPRS LAS 1.4 R15, tables 7-17).
  constexpr std::size_t kLength[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
  const int minor = las.format >= 6 ? 4 : 2;
  const std::size_t header = minor == 4 ? 375 : 227, record = kLength[las.format];
  std::vector<std::uint8_t> out(header + record * las.xyz.size(), 0);
  auto put = [&](std::size_t at, auto v) { std::memcpy(out.data() + at, &v, sizeof v); };  // little-endian hosts
  std::memcpy(out.data(), "LASF", 4);
  out[24] = 1;
  out[25] = static_cast<std::uint8_t>(minor);
  put(94, static_cast<std::uint16_t>(header));
  put(96, static_cast<std::uint32_t>(header));
  put(104, static_cast<std::uint8_t>(las.format));
  put(105, static_cast<std::uint16_t>(record));
  if (las.format < 6) put(107, static_cast<std::uint32_t>(las.xyz.size()));
  if (minor == 4) put(247, static_cast<std::uint64_t>(las.xyz.size()));
  const double scale[3] = {las.scale.x, las.scale.y, las.scale.z}, offset[3] = {las.offset.x, las.offset.y, las.offset.z};
  for (std::size_t k = 0; k < 3; ++k) {
    put(131 + 8 * k, scale[k]);
    put(155 + 8 * k, offset[k]);
    double lo = 0, hi = 0;
    if (las.true_bounds && !las.xyz.empty()) {
      lo = std::numeric_limits<double>::infinity();
      hi = -lo;
      for (const auto& p : las.xyz) {
        lo = std::min(lo, p[k] * scale[k] + offset[k]);
        hi = std::max(hi, p[k] * scale[k] + offset[k]);
      }
    }
    put(179 + 16 * k, hi);
    put(187 + 16 * k, lo);
  }
  for (std::size_t i = 0; i < las.xyz.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k) put(header + i * record + 4 * k, las.xyz[i][k]);
  write_bytes(path, out);
}

/// R "processes" as threads of this process: each gets a StreamPart whose reductions meet the
/// others' at a barrier, as MPI_Allreduce would.
class InProcessGroup {
 public:
  explicit InProcessGroup(int size) : size_(size), barrier_(size) {}

  /// The part of member `rank` for points [first, end).
  StreamPart part(std::uint64_t first, std::uint64_t end) {
    StreamPart p;
    p.first = first;
    p.end = end;
    p.min_u64 = [this](std::span<std::uint64_t> d) { reduce(d, scratch_u64_, false); };
    p.min_u32 = [this](std::span<std::uint32_t> d) { reduce(d, scratch_u32_, false); };
    p.min_f64 = [this](std::span<double> d) { reduce(d, scratch_f64_, false); };
    p.sum_u64 = [this](std::span<std::uint64_t> d) { reduce(d, scratch_u64_, true); };
    p.any_failed = [this](bool mine) {
      barrier_.arrive_and_wait();
      {
        std::lock_guard lock(mutex_);
        failed_ |= mine ? 1 : 0;
      }
      barrier_.arrive_and_wait();
      const bool any = failed_ != 0;
      barrier_.arrive_and_wait();
      {
        std::lock_guard lock(mutex_);
        failed_ = 0;
      }
      barrier_.arrive_and_wait();
      return any;
    };
    return p;
  }

  /// Runs body(rank) on `size` threads, waits for all, and rethrows the first failure.
  void run(const std::function<void(int)>& body) {
    std::vector<std::thread> threads;
    std::vector<std::exception_ptr> failures(static_cast<std::size_t>(size_));
    for (int r = 0; r < size_; ++r)
      threads.emplace_back([&, r] {
        try {
          body(r);
        } catch (...) {
          failures[static_cast<std::size_t>(r)] = std::current_exception();
        }
      });
    for (std::thread& t : threads) t.join();
    for (const auto& f : failures)
      if (f) std::rethrow_exception(f);
  }

 private:
  template <class T>
  void reduce(std::span<T> data, std::vector<T>& scratch, bool sum) {
    barrier_.arrive_and_wait();
    {
      std::lock_guard lock(mutex_);
      if (!started_) {
        scratch.assign(data.begin(), data.end());
        started_ = true;
      } else {
        if (scratch.size() != data.size()) throw std::logic_error("reductions of different lengths");
        for (std::size_t i = 0; i < data.size(); ++i) scratch[i] = sum ? scratch[i] + data[i] : std::min(scratch[i], data[i]);
      }
    }
    barrier_.arrive_and_wait();
    std::copy(scratch.begin(), scratch.end(), data.begin());
    barrier_.arrive_and_wait();
    {
      std::lock_guard lock(mutex_);
      started_ = false;
    }
    barrier_.arrive_and_wait();
  }

  int size_;
  std::barrier<> barrier_;
  std::mutex mutex_;
  bool started_ = false;
  std::vector<std::uint64_t> scratch_u64_;
  std::vector<std::uint32_t> scratch_u32_;
  std::vector<double> scratch_f64_;
  int failed_ = 0;
};

}  // namespace pointvis::test
