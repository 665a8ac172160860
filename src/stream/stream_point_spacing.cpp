// The point spacing of a cloud too large for memory (stream.h, stream_point_spacing): the samples
// estimate_point_spacing would draw, and each one's nearest neighbour found in a pass over every
// point. Hand-written: a nearest-neighbour search whose queries are few and fixed and whose data
// stream by once is not what a k-d tree library offers.
//
// The samples are registered in a coarse hash grid of cell R / 2 (R the search radius), in every
// cell their ball's bounding box reaches (at most 125); each streamed point looks up only its own
// cell, which for most points of a large cloud holds no sample.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/stream.h"
#include "stream/chunk_pipeline.h"
#include "stream/stream_internal.h"
#include "core/parallel_for.h"
#include "visibility/spacing_sample.h"

namespace pointvis {
namespace {

// The search radius in cells of estimate_point_spacing's size; that function gives up after 16 of
// its own cells, which are a little larger (its box holds every point, not only the samples).
constexpr double kSearchCells = 24;
// Grid cells of half the radius: a sample's box reaches at most 5 per axis.
constexpr double kCellsPerRadius = 2;

struct Sample {
  std::uint64_t index;
  Vec3f position;
};

// The positions of the samples' points: read directly for fixed-size records, else in one pass.
void read_sample_positions(const std::string& path, const PointReadOptions& read, std::vector<Sample>& samples,
                           std::size_t* passes) {
  std::vector<std::uint64_t> wanted;
  for (const Sample& s : samples) wanted.push_back(s.index);
  std::sort(wanted.begin(), wanted.end());
  wanted.erase(std::unique(wanted.begin(), wanted.end()), wanted.end());
  std::vector<Vec3f> found(wanted.size());
  PointChunkReader reader(path, read);
  PointChunk chunk;
  if (reader.info().record_size > 0) {
    // Runs of consecutive indices at a time (all of them when every point is a sample).
    for (std::size_t k = 0; k < wanted.size();) {
      std::size_t run = k + 1;
      while (run < wanted.size() && wanted[run] == wanted[run - 1] + 1) ++run;
      reader.select(wanted[k], wanted[run - 1] + 1);
      std::size_t at = k;
      while (reader.next(chunk, std::size_t{1} << 16))
        for (const Vec3f& p : chunk.positions) found[at++] = p;
      k = run;
    }
  } else {
    std::size_t at = 0;
    while (at < wanted.size() && reader.next(chunk, std::size_t{1} << 20))
      for (std::size_t i = 0; i < chunk.size() && at < wanted.size(); ++i)
        if (chunk.first + i == wanted[at]) found[at++] = chunk.positions[i];
    ++*passes;
  }
  for (Sample& s : samples)
    s.position = found[static_cast<std::size_t>(std::lower_bound(wanted.begin(), wanted.end(), s.index) - wanted.begin())];
}

// Cells of side `cell` over the samples' box, as packed keys; and an open-addressing table from a
// cell to the samples whose ball reaches it.
class SampleGrid {
 public:
  SampleGrid(const std::vector<Sample>& samples, Vec3f lo, Vec3f hi, double radius)
      : inverse_cell_(kCellsPerRadius / radius) {
    for (std::size_t a = 0; a < 3; ++a) {
      near_lo_[a] = static_cast<double>(lo.*kAxes[a]) - radius;
      near_hi_[a] = static_cast<double>(hi.*kAxes[a]) + radius;
    }
    std::vector<std::pair<std::uint64_t, std::uint32_t>> entries;
    for (std::uint32_t s = 0; s < samples.size(); ++s) {
      const Vec3f p = samples[s].position;
      long long from[3], to[3];
      for (std::size_t a = 0; a < 3; ++a) {
        const double v = p.*kAxes[a];
        from[a] = coordinate(v - radius, a);
        to[a] = coordinate(v + radius, a);
      }
      for (long long x = from[0]; x <= to[0]; ++x)
        for (long long y = from[1]; y <= to[1]; ++y)
          for (long long z = from[2]; z <= to[2]; ++z) entries.emplace_back(key(x, y, z), s);
    }
    std::sort(entries.begin(), entries.end());
    std::size_t slots = 16;
    while (slots < 2 * entries.size()) slots <<= 1;
    // A bit per hash of an occupied cell, 32 bits per cell: most points of a large cloud are in no
    // sample's cells, and this dismisses them from a table that stays in cache, instead of a
    // probe of the larger one.
    filter_bits_ = 64;
    while (filter_bits_ < 32 * entries.size()) filter_bits_ <<= 1;
    filter_.assign(filter_bits_ / 64, 0);
    mask_ = slots - 1;
    table_.assign(slots, Slot{});
    for (std::size_t k = 0; k < entries.size();) {
      std::size_t end = k;
      while (end < entries.size() && entries[end].first == entries[k].first) members_.push_back(entries[end++].second);
      std::size_t slot = hash(entries[k].first) & mask_;
      while (table_[slot].end != 0) slot = (slot + 1) & mask_;
      table_[slot] = {entries[k].first, static_cast<std::uint32_t>(members_.size() - (end - k)),
                      static_cast<std::uint32_t>(members_.size())};
      filter_[filter_bit(entries[k].first) / 64] |= std::uint64_t{1} << (filter_bit(entries[k].first) % 64);
      k = end;
    }
  }

  /// The samples whose ball may hold p: [begin, end) of members(), empty when none.
  std::pair<std::uint32_t, std::uint32_t> near(Vec3f p) const {
    for (std::size_t a = 0; a < 3; ++a) {
      const double v = p.*kAxes[a];
      if (!(v >= near_lo_[a] && v <= near_hi_[a])) return {0, 0};
    }
    const std::uint64_t k = key(coordinate(p.x, 0), coordinate(p.y, 1), coordinate(p.z, 2));
    const std::size_t bit = filter_bit(k);
    if (!((filter_[bit / 64] >> (bit % 64)) & 1)) return {0, 0};
    for (std::size_t slot = hash(k) & mask_;; slot = (slot + 1) & mask_) {
      const Slot& s = table_[slot];
      if (s.end == 0) return {0, 0};
      if (s.key == k) return {s.begin, s.end};
    }
  }
  const std::vector<std::uint32_t>& members() const { return members_; }

 private:
  static constexpr float Vec3f::*kAxes[3] = {&Vec3f::x, &Vec3f::y, &Vec3f::z};
  struct Slot {
    std::uint64_t key = 0;
    std::uint32_t begin = 0, end = 0;  // end == 0: an empty slot (every used slot has a member)
  };
  // Cell coordinates relative to the box's corner minus one radius, so they are >= 0 for every
  // point near the box (others are dismissed before).
  long long coordinate(double v, std::size_t a) const {
    return static_cast<long long>((v - near_lo_[a]) * inverse_cell_);
  }
  static std::uint64_t key(long long x, long long y, long long z) {
    return (static_cast<std::uint64_t>(x) << 42) | (static_cast<std::uint64_t>(y) << 21) | static_cast<std::uint64_t>(z);
  }
  static std::size_t hash(std::uint64_t k) { return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> 20); }
  std::size_t filter_bit(std::uint64_t k) const {
    return static_cast<std::size_t>((k * 0xC2B2AE3D27D4EB4Full) >> 17) & (filter_bits_ - 1);
  }

  double inverse_cell_;
  double near_lo_[3], near_hi_[3];
  std::vector<Slot> table_;
  std::vector<std::uint32_t> members_;
  std::size_t mask_ = 0;
  std::vector<std::uint64_t> filter_;
  std::size_t filter_bits_ = 64;
};

}  // namespace

CoordinateBounds reduce_bounds(const CoordinateBounds& local, const StreamPart& part) {
  if (!part.min_f64) return local;
  // The max as the min of the negation (exact in double; infinities included).
  std::vector<double> v = {local.lo.x, local.lo.y, local.lo.z, -local.hi.x, -local.hi.y, -local.hi.z};
  part.min_f64(v);
  CoordinateBounds out;
  out.lo = {v[0], v[1], v[2]};
  out.hi = {-v[3], -v[4], -v[5]};
  return out;
}

double stream_point_spacing_pass(const std::string& path, std::size_t samples, std::uint64_t seed, const StreamPart& part,
                                 const PointReadOptions& read, CoordinateBounds* bounds, std::size_t* passes) {
  std::size_t passes_here = 0;
  std::vector<Sample> chosen;
  double radius = 0;
  std::uint64_t n = 0;
  agree(part, [&] {
    const PointFileInfo info = PointChunkReader(path, read).info();
    if (!info.count_known) ++passes_here;  // the counting scan of a text file
    n = count_points(info);
    if (n < 2 || samples == 0) return;
    // estimate_point_spacing's sample: the same draws from the same seed.
    detail::draw_spacing_samples(n, samples, seed, [&](std::uint64_t i) { chosen.push_back({i, {}}); });
    read_sample_positions(path, read, chosen, &passes_here);
    Vec3f lo = chosen[0].position, hi = lo;
    for (const Sample& s : chosen) {
      lo = {std::min(lo.x, s.position.x), std::min(lo.y, s.position.y), std::min(lo.z, s.position.z)};
      hi = {std::max(hi.x, s.position.x), std::max(hi.y, s.position.y), std::max(hi.z, s.position.z)};
    }
    // estimate_point_spacing's cell, over the samples' box.
    const double ex = double(hi.x) - lo.x, ey = double(hi.y) - lo.y, ez = double(hi.z) - lo.z;
    const double area = 2 * (ex * ey + ey * ez + ez * ex);
    double cell = std::sqrt(std::max(area, 1e-30) / static_cast<double>(n));
    cell = std::max(cell, std::max({ex, ey, ez}) / 1.0e6);
    radius = std::isfinite(cell) ? kSearchCells * cell : 0;
  });
  std::vector<double> best(chosen.size(), std::numeric_limits<double>::infinity());
  CoordinateBounds local;
  agree(part, [&] {
    if (chosen.empty() || !(radius > 0)) return;
    Vec3f lo = chosen[0].position, hi = lo;
    for (const Sample& s : chosen) {
      lo = {std::min(lo.x, s.position.x), std::min(lo.y, s.position.y), std::min(lo.z, s.position.z)};
      hi = {std::max(hi.x, s.position.x), std::max(hi.y, s.position.y), std::max(hi.z, s.position.z)};
    }
    const SampleGrid grid(chosen, lo, hi, radius);
    // A float bound a little above radius^2, so that rounding never dismisses a point within R.
    const float radius2 = static_cast<float>(radius * radius * 1.001);
    const int threads = resolved_threads(0);
    std::vector<std::vector<double>> per_thread(static_cast<std::size_t>(threads), best);
    PointChunkReader reader(path, read);
    reader.select(part.first, part.end);
    ChunkPipeline chunks(reader, std::size_t{1} << 20);
    while (const PointChunk* chunk = chunks.next()) {
      const std::size_t m = chunk->size();
      parallel_ranges(static_cast<std::size_t>(threads), threads, 1, [&](std::size_t b, std::size_t e) {
        for (std::size_t t = b; t < e; ++t) {
          std::vector<double>& mine = per_thread[t];
          const auto parts = static_cast<std::size_t>(threads);
          for (std::size_t i = m * t / parts; i < m * (t + 1) / parts; ++i) {
            const Vec3f q = chunk->positions[i];
            const auto [begin, end] = grid.near(q);
            for (std::uint32_t k = begin; k < end; ++k) {
              const std::uint32_t s = grid.members()[k];
              if (chosen[s].index == chunk->first + i) continue;
              // estimate_point_spacing's arithmetic: the difference in float, its length in double.
              const Vec3f d = q - chosen[s].position;
              if (!(d.x * d.x + d.y * d.y + d.z * d.z <= radius2)) continue;  // far: skip the exact length
              const double dist = std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z);
              if (dist > 0 && dist <= radius) mine[s] = std::min(mine[s], dist);
            }
          }
        }
      });
    }
    ++passes_here;
    for (const auto& mine : per_thread)
      for (std::size_t s = 0; s < best.size(); ++s) best[s] = std::min(best[s], mine[s]);
    local = reader.coordinate_bounds();
  });
  if (part.min_f64 && !best.empty()) part.min_f64(best);
  if (bounds) *bounds = local;
  if (passes) *passes += passes_here;
  std::vector<double> nearest;
  for (double d : best)
    if (std::isfinite(d)) nearest.push_back(d);
  if (nearest.empty()) return 0;
  std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2), nearest.end());
  return nearest[nearest.size() / 2];
}

double stream_point_spacing(const std::string& path, std::size_t samples, std::uint64_t seed, const StreamPart& part,
                            const PointReadOptions& read) {
  return stream_point_spacing_pass(path, samples, seed, part, read, nullptr, nullptr);
}

}  // namespace pointvis
