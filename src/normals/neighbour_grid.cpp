// Exact k-nearest neighbours on a hierarchy of uniform grids (neighbour_grid.h).
//
// The finite points are sorted by the Morton code of their finest cell, so every cell of every
// level (cells 2^m finer cells across) is one contiguous run of the sorted array, found through
// a hash table per level. The finest cells set only that order: the levels searched start at
// m = 1 (below, search). A query measures the points of its cell's 3 x 3 x 3 block at the first
// level and keeps the k nearest; the list is exact when its k-th distance is below the distance
// from the query to the block's faces (nothing outside can be nearer). When it is not (sparse
// regions, the k-th neighbour farther than a cell), the query moves to coarser levels, and at the
// coarsest grows the block ring by ring, so every answer is the brute-force one.
#include "core/huge_pages.h"
#include "core/radix_sort.h"
#include "normals/neighbour_grid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "pointvis/point_cloud.h"
#include "core/parallel_for.h"

namespace pointvis::detail {
namespace {

constexpr int kBits = 21;  // per axis, 63-bit Morton codes
constexpr std::uint64_t kMaxCells = (std::uint64_t{1} << kBits) - 1;

std::uint64_t spread_bits_by_3(std::uint64_t v) {
  v &= 0x1FFFFF;
  v = (v | (v << 32)) & 0x1F00000000FFFFull;
  v = (v | (v << 16)) & 0x1F0000FF0000FFull;
  v = (v | (v << 8)) & 0x100F00F00F00F00Full;
  v = (v | (v << 4)) & 0x10C30C30C30C30C3ull;
  v = (v | (v << 2)) & 0x1249249249249249ull;
  return v;
}

std::uint64_t morton(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
  return spread_bits_by_3(x) | (spread_bits_by_3(y) << 1) | (spread_bits_by_3(z) << 2);
}

std::uint64_t compact_bits_by_3(std::uint64_t v) {
  v &= 0x1249249249249249ull;
  v = (v ^ (v >> 2)) & 0x10C30C30C30C30C3ull;
  v = (v ^ (v >> 4)) & 0x100F00F00F00F00Full;
  v = (v ^ (v >> 8)) & 0x1F0000FF0000FFull;
  v = (v ^ (v >> 16)) & 0x1F00000000FFFFull;
  v = (v ^ (v >> 32)) & 0x1FFFFF;
  return v;
}

std::uint64_t hash_key(std::uint64_t key) { return (key + 1) * 0x9E3779B97F4A7C15ull; }

// Lists of up to this many neighbours are selected by insertion into the sorted list (search),
// longer ones by partitions.
constexpr std::size_t kInsertionList = 64;
// Lists of up to this many kept candidates are ordered by rank instead (search). 64 rather than
// 32: the 32 nearest (what a noisy cloud's estimate asks for) on 10^6 dragon points took 0.75 s
// against 0.97 s, with noise of 0.5 % of the diagonal 1.32 against 1.56 s; the 16 nearest the
// same (a scratch probe, one thread, medians of 5). 128 was no better for 32 (1.43 against 1.37 s).
constexpr std::size_t kRankList = 64;
// The fractions of a query's first bound on its k-th squared distance tried for a tighter one.
constexpr int kBoundSteps = 8;
constexpr float kBoundFractions[kBoundSteps] = {0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f, 0.9f, 1.0f};

}  // namespace

NeighbourGrid::NeighbourGrid(std::span<const Vec3f> positions, double cell_size, int threads) {
  // The finite points' box, per chunk on the threads, then over the chunks.
  struct Box {
    Vec3d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
             std::numeric_limits<double>::infinity()};
    Vec3d hi = -lo;
    std::size_t finite = 0;
  };
  constexpr std::size_t kChunk = 1 << 16;
  std::vector<Box> boxes((positions.size() + kChunk - 1) / kChunk);
  parallel_ranges(boxes.size(), threads, 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c) {
      Box& box = boxes[c];
      for (std::size_t i = c * kChunk; i < std::min(positions.size(), (c + 1) * kChunk); ++i) {
        if (!is_finite(positions[i])) continue;
        const Vec3d p = to_double(positions[i]);
        box.lo = {std::min(box.lo.x, p.x), std::min(box.lo.y, p.y), std::min(box.lo.z, p.z)};
        box.hi = {std::max(box.hi.x, p.x), std::max(box.hi.y, p.y), std::max(box.hi.z, p.z)};
        ++box.finite;
      }
    }
  });
  Box all;
  for (const Box& box : boxes) {
    all.lo = {std::min(all.lo.x, box.lo.x), std::min(all.lo.y, box.lo.y), std::min(all.lo.z, box.lo.z)};
    all.hi = {std::max(all.hi.x, box.hi.x), std::max(all.hi.y, box.hi.y), std::max(all.hi.z, box.hi.z)};
    all.finite += box.finite;
  }
  if (all.finite == 0) return;
  const Vec3d lo = all.lo, hi = all.hi;
  lo_ = lo;
  const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  cell_ = std::max({cell_size, extent / static_cast<double>(kMaxCells - 1), 1e-30});
  if (!std::isfinite(cell_) || !(cell_ > 0)) cell_ = 1;
  cells_per_axis_ = std::min<std::uint64_t>(kMaxCells, static_cast<std::uint64_t>(extent / cell_) + 1);

  // Each finite point keyed by its finest cell's Morton code, then sorted by (code, index).
  struct Keyed {
    std::uint64_t code;
    std::uint32_t index;
  };
  std::vector<std::size_t> first_of_chunk(boxes.size() + 1, 0);
  for (std::size_t c = 0; c < boxes.size(); ++c) first_of_chunk[c + 1] = first_of_chunk[c] + boxes[c].finite;
  HugeArray<Keyed> keyed;
  keyed.resize_for_overwrite(all.finite);
  auto coord = [&](double v, double origin) {
    return std::min<std::uint64_t>(cells_per_axis_ - 1, static_cast<std::uint64_t>(std::max(0.0, (v - origin) / cell_)));
  };
  parallel_ranges(boxes.size(), threads, 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c) {
      std::size_t j = first_of_chunk[c];
      for (std::size_t i = c * kChunk; i < std::min(positions.size(), (c + 1) * kChunk); ++i) {
        if (!is_finite(positions[i])) continue;
        const Vec3d p = to_double(positions[i]);
        keyed[j++] = {morton(coord(p.x, lo.x), coord(p.y, lo.y), coord(p.z, lo.z)), static_cast<std::uint32_t>(i)};
      }
    }
  });
  // The points come in index order, so a stable sort by code orders them by (code, index); the
  // codes have 3 bits per doubling of the cells across.
  const int code_bits = 3 * static_cast<int>(std::bit_width(cells_per_axis_ - 1));
  const std::span<const Keyed> unsorted(keyed.data(), keyed.size());
  const HugeArray<Keyed> sorted =
      stable_radix_sort<Keyed>({&unsorted, 1}, [](const Keyed& k) { return k.code; }, code_bits, threads, &keyed);
  positions_.resize_for_overwrite(sorted.size());
  original_.resize_for_overwrite(sorted.size());
  codes_.resize_for_overwrite(sorted.size());
  parallel_ranges(sorted.size(), threads, kChunk, [&](std::size_t begin, std::size_t end) {
    for (std::size_t j = begin; j < end; ++j) {
      positions_[j] = positions[sorted[j].index];
      original_[j] = sorted[j].index;
      codes_[j] = sorted[j].code;
    }
  });

  // Level m: cells 2^m finest cells across; up to the level with a single cell per axis. No table
  // for m = 0 unless it is that level: no query starts there (search). Each level's cells are
  // runs of the sorted points, found from the runs of the level below (a cell of level m is 8
  // consecutive cells of level m - 1 at most), so only the first pass reads every point.
  struct Run {
    std::uint64_t key;
    std::uint32_t begin, end;
  };
  std::vector<Run> runs;
  const int first_level = cells_per_axis_ > 1 ? 1 : 0;
  for (std::size_t j = 0; j < codes_.size();) {
    const std::uint64_t key = codes_[j] >> (3 * first_level);
    std::size_t e = j + 1;
    while (e < codes_.size() && (codes_[e] >> (3 * first_level)) == key) ++e;
    runs.push_back({key, static_cast<std::uint32_t>(j), static_cast<std::uint32_t>(e)});
    j = e;
  }
  for (int m = first_level;; ++m) {
    Level level;
    level.shift = 3 * m;
    std::size_t slots = 2;
    while (slots < 2 * runs.size()) slots <<= 1;
    level.mask = slots - 1;
    assign_huge(level.keys, slots);
    assign_huge(level.begin, slots);
    assign_huge(level.end, slots);
    for (const Run& run : runs) {
      std::uint64_t slot = hash_key(run.key) & level.mask;
      while (level.keys[slot] != 0) slot = (slot + 1) & level.mask;
      level.keys[slot] = run.key + 1;
      level.begin[slot] = run.begin;
      level.end[slot] = run.end;
    }
    levels_.push_back(std::move(level));
    if ((cells_per_axis_ >> m) <= 1 || m >= kBits) break;
    // The next level's runs: consecutive runs whose keys agree above their last 3 bits.
    std::size_t merged = 0;
    for (std::size_t r = 0; r < runs.size(); ++r) {
      const std::uint64_t key = runs[r].key >> 3;
      if (merged > 0 && runs[merged - 1].key == key) {
        runs[merged - 1].end = runs[r].end;
      } else {
        runs[merged++] = {key, runs[r].begin, runs[r].end};
      }
    }
    runs.resize(merged);
  }
}

bool NeighbourGrid::cell_range(const Level& level, std::uint64_t x, std::uint64_t y, std::uint64_t z, std::uint32_t& b,
                               std::uint32_t& e) const {
  const std::uint64_t key = morton(x, y, z);
  for (std::uint64_t slot = hash_key(key) & level.mask;; slot = (slot + 1) & level.mask) {
    const std::uint64_t stored = level.keys[slot];
    if (stored == 0) return false;
    if (stored == key + 1) {
      b = level.begin[slot];
      e = level.end[slot];
      return true;
    }
  }
}

// A block 3 cells across spans 2 cells of the level above on each axis (1 at the grid's edge),
// whose runs of the sorted points hold its 27 cells and 37 others, in Morton order: 8 hash lookups
// and one pass over those runs, keeping the points whose cell is in the block, instead of 27
// lookups, most of them cache misses (a third of the gather's time was the load of the slot's
// key). On 10^6 dragon points, one thread, a scratch probe of every query: 0.51 -> 0.44 s
// (medians of 7 alternating runs); on the same points with noise of 0.5 % of the diagonal, whose
// blocks are full volumes, 0.89 s either way (9 runs). The same answers bit for bit.
void NeighbourGrid::gather_from_parents(std::size_t l, std::uint64_t cx, std::uint64_t cy, std::uint64_t cz,
                                        Scratch& scratch) const {
  const Level& level = levels_[l];
  const Level& parent = levels_[l + 1];
  const std::uint64_t cells = ((cells_per_axis_ - 1) >> (level.shift / 3)) + 1;
  const std::uint64_t centre[3] = {cx, cy, cz};
  std::uint64_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = centre[a] > 0 ? centre[a] - 1 : 0;
    hi[a] = std::min(cells - 1, centre[a] + 1);
  }
  // Per parent cell: its run, and which of its 8 children (Morton bits x | y << 1 | z << 2) are
  // in the block.
  std::uint32_t begins[8], ends[8];
  std::uint8_t wanted[8];
  std::size_t runs = 0, total = 0;
  for (std::uint64_t pz = lo[2] >> 1; pz <= hi[2] >> 1; ++pz)
    for (std::uint64_t py = lo[1] >> 1; py <= hi[1] >> 1; ++py)
      for (std::uint64_t px = lo[0] >> 1; px <= hi[0] >> 1; ++px) {
        std::uint32_t b = 0, e = 0;
        if (!cell_range(parent, px, py, pz, b, e)) continue;
        unsigned children = 0;
        for (unsigned child = 0; child < 8; ++child) {
          const std::uint64_t x = 2 * px + (child & 1), y = 2 * py + ((child >> 1) & 1), z = 2 * pz + (child >> 2);
          const bool inside = x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1] && z >= lo[2] && z <= hi[2];
          children |= (inside ? 1u : 0u) << child;
        }
        begins[runs] = b;
        ends[runs] = e;
        wanted[runs] = static_cast<std::uint8_t>(children);
        ++runs;
        total += e - b;
      }
  scratch.xs.resize(total);
  scratch.ys.resize(total);
  scratch.zs.resize(total);
  scratch.ids.resize(total);
  float* xs = scratch.xs.data();
  float* ys = scratch.ys.data();
  float* zs = scratch.zs.data();
  std::uint32_t* ids = scratch.ids.data();
  std::size_t count = 0;
  for (std::size_t r = 0; r < runs; ++r) {
    const unsigned children = wanted[r];
    // Every point is written; only those of a wanted child advance the count (no branch).
    for (std::uint32_t s = begins[r]; s < ends[r]; ++s) {
      xs[count] = positions_[s].x;
      ys[count] = positions_[s].y;
      zs[count] = positions_[s].z;
      ids[count] = original_[s];
      count += (children >> ((codes_[s] >> level.shift) & 7)) & 1;
    }
  }
  scratch.xs.resize(count);
  scratch.ys.resize(count);
  scratch.zs.resize(count);
  scratch.ids.resize(count);
  scratch.keys.resize(count);
  scratch.d2.resize(count);
  scratch.last_k = 0;
}

void NeighbourGrid::gather(std::size_t l, std::uint64_t cx, std::uint64_t cy, std::uint64_t cz, int ring,
                           Scratch& scratch) const {
  if (ring == 1 && l + 1 < levels_.size()) return gather_from_parents(l, cx, cy, cz, scratch);
  const Level& level = levels_[l];
  scratch.xs.clear();
  scratch.ys.clear();
  scratch.zs.clear();
  scratch.ids.clear();
  const auto cells = static_cast<long long>((cells_per_axis_ - 1) >> (level.shift / 3)) + 1;
  const auto r = static_cast<long long>(ring);
  const auto x0 = std::max(0LL, static_cast<long long>(cx) - r), x1 = std::min(cells - 1, static_cast<long long>(cx) + r);
  const auto y0 = std::max(0LL, static_cast<long long>(cy) - r), y1 = std::min(cells - 1, static_cast<long long>(cy) + r);
  const auto z0 = std::max(0LL, static_cast<long long>(cz) - r), z1 = std::min(cells - 1, static_cast<long long>(cz) + r);
  for (long long z = z0; z <= z1; ++z)
    for (long long y = y0; y <= y1; ++y)
      for (long long x = x0; x <= x1; ++x) {
        std::uint32_t b = 0, e = 0;
        if (!cell_range(level, static_cast<std::uint64_t>(x), static_cast<std::uint64_t>(y), static_cast<std::uint64_t>(z), b, e))
          continue;
        for (std::uint32_t s = b; s < e; ++s) {
          scratch.xs.push_back(positions_[s].x);
          scratch.ys.push_back(positions_[s].y);
          scratch.zs.push_back(positions_[s].z);
          scratch.ids.push_back(original_[s]);
        }
      }
  scratch.keys.resize(scratch.ids.size());
  scratch.d2.resize(scratch.ids.size());
  scratch.last_k = 0;
}

std::size_t NeighbourGrid::nearest(std::size_t j, std::size_t k, std::uint32_t* indices, float* squared_distances,
                                   Scratch& scratch, Vec3f* points) const {
  if (k == 0 || positions_.empty()) return 0;
  return search(positions_[j], codes_[j], k, indices, squared_distances, scratch, points);
}

std::size_t NeighbourGrid::nearest_to(Vec3f q, std::size_t k, std::uint32_t* indices, float* squared_distances,
                                      Scratch& scratch, Vec3f* points) const {
  if (k == 0 || positions_.empty() || !is_finite(q)) return 0;
  auto coord = [&](double v, double origin) {
    const double c = std::clamp((v - origin) / cell_, 0.0, static_cast<double>(cells_per_axis_ - 1));
    return static_cast<std::uint64_t>(c);
  };
  const Vec3d p = to_double(q);
  return search(q, morton(coord(p.x, lo_.x), coord(p.y, lo_.y), coord(p.z, lo_.z)), k, indices, squared_distances,
                scratch, points);
}

std::size_t NeighbourGrid::search(Vec3f q, std::uint64_t code, std::size_t k, std::uint32_t* indices,
                                  float* squared_distances, Scratch& scratch, Vec3f* points) const {
  const std::uint64_t fx = compact_bits_by_3(code), fy = compact_bits_by_3(code >> 1), fz = compact_bits_by_3(code >> 2);
  const std::size_t want = std::min(k, positions_.size());
  if (scratch.last_slots.size() < want) {
    scratch.last_slots.resize(want);
  }
  const int top = static_cast<int>(levels_.size()) - 1;
  // levels_[0] has cells twice the finest across (m = 1): the cell's list is gathered once for 8
  // times as many queries as on the finest cells, and bounding each query by the previous one's
  // neighbours (below) keeps its selection short however long the list. Measured
  // (bench/normals_bench.cpp, 10^6 points on the dragon, one thread, before that start): 4.2 s of
  // CPU for unoriented normals from the finest cells, 1.8 s from m = 1. The finest cells still set
  // the order of the points (order()), so the answers, and everything visited in that order, are
  // what they were.
  for (int l = 0, ring = 1;;) {
    const Level& level = levels_[static_cast<std::size_t>(l)];
    const int m = level.shift / 3;
    const std::uint64_t cx = fx >> m, cy = fy >> m, cz = fz >> m;
    const std::uint64_t block = (code >> level.shift) * 64 + static_cast<std::uint64_t>(ring);
    if (scratch.block_level != l || scratch.block_key != block) {
      gather(static_cast<std::size_t>(l), cx, cy, cz, ring, scratch);
      scratch.block_level = l;
      scratch.block_key = block;
    }
    // The squared distance to every candidate, in a loop that vectorises.
    const std::size_t count = scratch.ids.size();
    const float* xs = scratch.xs.data();
    const float* ys = scratch.ys.data();
    const float* zs = scratch.zs.data();
    float* d2s = scratch.d2.data();
    for (std::size_t c = 0; c < count; ++c) {
      const float dx = xs[c] - q.x, dy = ys[c] - q.y, dz = zs[c] - q.z;
      d2s[c] = (dx * dx + dy * dy) + dz * dz;
    }
    // Keys (distance bits << 32) | slot: a distance is a float >= 0, whose bits order as the
    // floats do, so one integer comparison orders by distance, then slot.
    const auto key_of = [&](std::size_t c) { return std::uint64_t{std::bit_cast<std::uint32_t>(d2s[c])} << 32 | c; };
    const auto distance_of = [](std::uint64_t key) { return std::bit_cast<float>(static_cast<std::uint32_t>(key >> 32)); };
    std::uint64_t* keys = scratch.keys.data();
    const std::size_t found = std::min(want, count);
    // A bound on this query's k-th distance: the farthest of `found` points known to be
    // candidates within it. The previous query's neighbours are that where they came from this
    // block (their slots, their distances to this query just computed); from the block before,
    // their positions bound it where at least `found` candidates lie within the farthest of them.
    // Only the candidates within the bound are kept (a pass without branches), a few times k or
    // fewer, and selected among: the same list as selecting among all.
    float bound = std::numeric_limits<float>::infinity();
    if (found > 0 && scratch.last_k == found) {
      bound = 0;
      for (std::size_t n = 0; n < found; ++n) bound = std::max(bound, d2s[scratch.last_slots[n]]);
    } else if (found > 0 && scratch.last_points.size() == found) {
      bound = 0;
      for (const Vec3f& p : scratch.last_points) {
        const float dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
        bound = std::max(bound, (dx * dx + dy * dy) + dz * dz);
      }
    }
    // Then a tighter bound where one is known: the least of kBoundSteps fractions of it that
    // still has `found` candidates within (counted in a loop without branches that vectorises).
    // On 10^6 dragon points, one thread, this took the candidates kept per query from 38.6 to
    // 20.6 of 111, and the ones inserted below from 11.5 to 2.6 (a scratch probe of every query).
    if (found > 0 && std::isfinite(bound) && count > 2 * found) {
      float fraction[kBoundSteps];
      unsigned within[kBoundSteps] = {};
      for (int i = 0; i < kBoundSteps; ++i) fraction[i] = bound * kBoundFractions[i];
      for (std::size_t c = 0; c < count; ++c)
        for (int i = 0; i < kBoundSteps; ++i) within[i] += d2s[c] <= fraction[i] ? 1u : 0u;
      for (int i = 0; i < kBoundSteps; ++i)
        if (within[i] >= found) {
          bound = fraction[i];
          break;
        }
    }
    std::size_t kept = 0;
    for (std::size_t c = 0; c < count; ++c) {
      keys[kept] = key_of(c);
      kept += d2s[c] <= bound ? 1 : 0;
    }
    if (kept < found) {
      for (std::size_t c = 0; c < count; ++c) keys[c] = key_of(c);
      kept = count;
    }
    // Then the `found` smallest lead, sorted, and any candidate at the last one's distance is among
    // the others kept (its distance is within the bound). A short list: the first `found` kept
    // sorted, then each other one inserted where it is nearer than the last of them (the list stays
    // `found` long; the one it pushes out goes behind it). Measured against the list started from
    // the previous query's neighbours and every candidate tried against it (a probe of 10^6
    // queries on one thread, 10^6 dragon points, the least of 12 runs each): 16 nearest 0.779 ->
    // 0.688 s, 32 nearest 1.470 -> 1.329 s, on the same points with noise of 0.5 % of the diagonal
    // 1.817 -> 1.701 and 2.492 -> 2.404 s; the same answers bit for bit. Sorting the kept
    // candidates whole, or partitioning them, was no faster than before. Whole commands
    // (`pointvis normals` and `visible` on 10^6 points without normals) moved within the noise.
    // Up to kRankList kept, each goes straight to its rank among them: the count of those
    // before it by (distance, slot), in 32-bit compares without branches that vectorise. With the
    // bound above, on the same probe the queries took 0.51-0.52 s against 0.69-0.71 s
    // (medians of 11 alternating runs; 0.65-0.66 s with the bound and insertion alone), the same
    // answers bit for bit.
    if (found > 0 && kept <= kRankList) {
      std::int32_t distance_bits[kRankList];
      std::uint64_t unsorted[kRankList];
      const auto n = static_cast<std::int32_t>(kept);
      for (std::int32_t a = 0; a < n; ++a) {
        unsorted[a] = keys[a];
        distance_bits[a] = static_cast<std::int32_t>(keys[a] >> 32);  // >= 0: a float >= 0
      }
      for (std::int32_t a = 0; a < n; ++a) {
        const std::int32_t d = distance_bits[a];
        std::int32_t rank = 0;
        // Kept in slot order, so an equal distance before `a` has a lower slot.
        for (std::int32_t b = 0; b < n; ++b) rank += (distance_bits[b] < d) | ((distance_bits[b] == d) & (b < a));
        keys[rank] = unsorted[a];
      }
    } else if (found > 0 && found <= kInsertionList) {
      for (std::size_t a = 1; a < found; ++a) {
        const std::uint64_t key = keys[a];
        std::size_t at = a;
        for (; at > 0 && keys[at - 1] > key; --at) keys[at] = keys[at - 1];
        keys[at] = key;
      }
      for (std::size_t a = found; a < kept; ++a) {
        const std::uint64_t key = keys[a];
        if (key >= keys[found - 1]) continue;
        keys[a] = keys[found - 1];
        std::size_t at = found - 1;
        for (; at > 0 && keys[at - 1] > key; --at) keys[at] = keys[at - 1];
        keys[at] = key;
      }
    } else {
      if (found < kept) std::nth_element(keys, keys + found - 1, keys + kept);
      std::sort(keys, keys + found);
    }
    // Equal distances go by original index, as brute force orders them; slots do not follow it.
    // Where two of the chosen, or the last chosen and one left out, are at one distance (rare
    // but for duplicates and quantised coordinates), select again by (distance, original index).
    bool tie = false;
    for (std::size_t n = 1; n < found; ++n) tie = tie || keys[n] >> 32 == keys[n - 1] >> 32;
    if (!tie && found > 0)
      for (std::size_t n = found; n < kept && !tie; ++n) tie = keys[n] >> 32 == keys[found - 1] >> 32;
    if (tie) {
      for (std::size_t c = 0; c < count; ++c) keys[c] = (key_of(c) & ~0xFFFFFFFFull) | scratch.ids[c];
      if (found < count) std::nth_element(keys, keys + found - 1, keys + count);
      std::sort(keys, keys + found);
      for (std::size_t n = 0; n < found; ++n) {
        indices[n] = static_cast<std::uint32_t>(keys[n]);
        squared_distances[n] = distance_of(keys[n]);
        if (points) {
          const auto slot = static_cast<std::size_t>(
              std::find(scratch.ids.begin(), scratch.ids.end(), indices[n]) - scratch.ids.begin());
          points[n] = {xs[slot], ys[slot], zs[slot]};
        }
      }
      scratch.last_k = 0;  // the keys hold indices, not slots: no start for the next query
      scratch.last_points.clear();
    } else {
      for (std::size_t n = 0; n < found; ++n) {
        const auto slot = static_cast<std::uint32_t>(keys[n]);
        indices[n] = scratch.ids[slot];
        squared_distances[n] = distance_of(keys[n]);
        if (points) points[n] = {xs[slot], ys[slot], zs[slot]};
        scratch.last_slots[n] = slot;
      }
      scratch.last_k = found;
      scratch.last_points.resize(found);
      for (std::size_t n = 0; n < found; ++n) {
        const std::uint32_t slot = scratch.last_slots[n];
        scratch.last_points[n] = {xs[slot], ys[slot], zs[slot]};
      }
    }
    // Nothing outside the block is nearer than its nearest face (sides at the grid's edge have
    // nothing beyond them).
    const double size = cell_ * static_cast<double>(std::uint64_t{1} << m);
    const auto cells = ((cells_per_axis_ - 1) >> m) + 1;
    double guaranteed = std::numeric_limits<double>::infinity();
    const double qs[3] = {q.x - lo_.x, q.y - lo_.y, q.z - lo_.z};
    const std::uint64_t cs[3] = {cx, cy, cz};
    const auto r = static_cast<std::uint64_t>(ring);
    for (int a = 0; a < 3; ++a) {
      if (cs[a] > r) guaranteed = std::min(guaranteed, qs[a] - static_cast<double>(cs[a] - r) * size);
      if (cs[a] + r + 1 < cells) guaranteed = std::min(guaranteed, static_cast<double>(cs[a] + r + 1) * size - qs[a]);
    }
    const bool complete = found == want && static_cast<double>(squared_distances[want - 1]) <
                                               guaranteed * guaranteed * (1 - 1e-5);
    if (complete || std::isinf(guaranteed)) return found;
    if (l < top) {
      ++l;
    } else {
      ++ring;
    }
  }
}

namespace {

// The finest cell over the median k-th neighbour distance that cell_for_neighbours gives on an
// even random sample of a surface (k-th distance about 4.5 spacings for k = 16, cell 3.4), where
// the first level's blocks are 2 cells, 1.5 k-th distances, from their centre cell's edge.
// Measured on 10^6 dragon points with noise of 0.5 % of the diagonal (a scratch loop of 10^6
// queries, one thread): cells of 0.5, 0.6, 0.7, 0.85 and 1 times the surface rule's took 1.56,
// 1.33, 1.27, 1.40 and 1.61 s; the rule's own cell there is 1.18 k-th distances.
constexpr double kCellPerKthDistance = 0.75;
// The sample, and how far the measured cell may stray from the assumed one before a rebuild pays.
constexpr std::size_t kCellSample = 512;
constexpr double kCellTolerance = 1.3;

}  // namespace

NeighbourGrid grid_for_neighbours(std::span<const Vec3f> positions, double spacing, std::size_t k, int threads) {
  const double assumed = cell_for_neighbours(spacing, k);
  NeighbourGrid grid(positions, assumed, threads);
  if (!(assumed > 0) || k == 0 || grid.size() <= k) return grid;
  std::vector<float> kth;
  NeighbourGrid::Scratch scratch;
  std::vector<std::uint32_t> indices(k);
  std::vector<float> squared(k);
  const std::size_t stride = std::max<std::size_t>(1, grid.size() / kCellSample);
  for (std::size_t j = stride / 2; j < grid.size(); j += stride)
    if (grid.nearest(j, k, indices.data(), squared.data(), scratch) == k) kth.push_back(std::sqrt(squared[k - 1]));
  if (kth.empty()) return grid;
  std::nth_element(kth.begin(), kth.begin() + static_cast<std::ptrdiff_t>(kth.size() / 2), kth.end());
  const double measured = kCellPerKthDistance * static_cast<double>(kth[kth.size() / 2]);
  if (!(measured > 0) || (measured * kCellTolerance > assumed && measured < assumed * kCellTolerance)) return grid;
  return NeighbourGrid(positions, measured, threads);
}

}  // namespace pointvis::detail
