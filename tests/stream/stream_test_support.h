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

/// The file through a PointChunkReader, `chunk` points at a time; `origin` is the reader's.
/// `origin_guess_held`: whether the coordinate bounds of the pass give that origin.
inline PointCloud read_in_chunks(const std::string& path, std::size_t chunk, const PointReadOptions& options = {},
                                 bool* origin_guess_held = nullptr) {
  PointChunkReader reader(path, options);
  PointCloud cloud;
  PointChunk c;
  while (reader.next(c, chunk)) {
    if (c.first != cloud.size()) throw std::logic_error("chunk out of order");
    cloud.positions.insert(cloud.positions.end(), c.positions.begin(), c.positions.end());
    cloud.normals.insert(cloud.normals.end(), c.normals.begin(), c.normals.end());
  }
  cloud.origin = reader.info().origin;
  if (origin_guess_held != nullptr) *origin_guess_held = origin_for_bounds(reader.info(), reader.coordinate_bounds()) == cloud.origin;
  return cloud;
}

/// `cloud` as a binary PLY of double coordinates (an origin of (1e5, 0, 0): write_ply writes world
/// coordinates in double) in which vertex `bad`'s x is 1e300: no reader can keep that as a float,
/// so reading the file fails at that vertex and nowhere before it (a bad record half-way).
inline void write_ply_with_a_bad_vertex(const std::string& path, PointCloud cloud, std::size_t bad) {
  cloud.origin = {1e5, 0, 0};
  write_ply(path, cloud);
  std::string bytes = read_text(path);
  const std::size_t payload = bytes.find("end_header\n") + 11;
  if (bytes.find("property double x\nproperty double y\nproperty double z\n") > payload)
    throw std::logic_error("write_ply did not write double coordinates");
  const std::size_t record = 3 * sizeof(double) + (cloud.has_normals() ? 3 * sizeof(float) : 0);
  const double huge = 1e300;  // little-endian, as write_ply writes by default on this machine
  std::memcpy(bytes.data() + payload + bad * record, &huge, sizeof huge);
  write_text(path, bytes);
}

/// read_in_chunks in the whole file's frame, as a streamed run reads it: a first pass with the
/// reader's guess of the origin, and, when its coordinate bounds tell another, a second pass with
/// that one (point_stream.h). `repeated`: whether the second pass was needed.
inline PointCloud read_in_chunks_in_file_frame(const std::string& path, std::size_t chunk, bool* repeated = nullptr) {
  bool held = false;
  PointCloud first = read_in_chunks(path, chunk, {}, &held);
  if (repeated != nullptr) *repeated = !held;
  if (held) return first;
  PointChunkReader probe(path);
  PointChunk c;
  while (probe.next(c, chunk)) {
  }
  PointReadOptions options;
  options.origin = origin_for_bounds(probe.info(), probe.coordinate_bounds());
  return read_in_chunks(path, chunk, options);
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
