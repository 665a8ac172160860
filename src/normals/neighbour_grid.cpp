// Exact k-nearest neighbours on a hierarchy of uniform grids (neighbour_grid.h).
//
// The finite points are sorted by the Morton code of their finest cell, so every cell of every
// level (cells 2^m finer cells across) is one contiguous run of the sorted array, found through
// a hash table per level. The finest cells set only that order: the levels searched start at
// m = 1 (below, search). A query scans the points of its cell's 3 x 3 x 3 block at the first
// level; the list is exact when its k-th distance is below the distance from the query to the
// block's faces (nothing outside can be nearer). When it is not (sparse regions, the k-th
// neighbour farther than a cell), the query moves to coarser levels, and at the coarsest grows
// the block ring by ring, so every answer is the brute-force one.
#include "core/huge_pages.h"
#include "normals/neighbour_grid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "pointvis/point_cloud.h"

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

}  // namespace

NeighbourGrid::NeighbourGrid(std::span<const Vec3f> positions, double cell_size) {
  std::vector<std::uint32_t> finite;
  reserve_huge(finite, positions.size());
  Vec3d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
           std::numeric_limits<double>::infinity()};
  Vec3d hi = -lo;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!is_finite(positions[i])) continue;
    finite.push_back(static_cast<std::uint32_t>(i));
    const Vec3d p = to_double(positions[i]);
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  if (finite.empty()) return;
  lo_ = lo;
  const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  cell_ = std::max({cell_size, extent / static_cast<double>(kMaxCells - 1), 1e-30});
  if (!std::isfinite(cell_) || !(cell_ > 0)) cell_ = 1;
  cells_per_axis_ = std::min<std::uint64_t>(kMaxCells, static_cast<std::uint64_t>(extent / cell_) + 1);

  struct Keyed {
    std::uint64_t code;
    std::uint32_t index;
  };
  std::vector<Keyed> keyed;
  assign_huge(keyed, finite.size());
  auto coord = [&](double v, double origin) {
    return std::min<std::uint64_t>(cells_per_axis_ - 1, static_cast<std::uint64_t>(std::max(0.0, (v - origin) / cell_)));
  };
  for (std::size_t j = 0; j < finite.size(); ++j) {
    const Vec3d p = to_double(positions[finite[j]]);
    keyed[j] = {morton(coord(p.x, lo.x), coord(p.y, lo.y), coord(p.z, lo.z)), finite[j]};
  }
  std::sort(keyed.begin(), keyed.end(),
            [](const Keyed& a, const Keyed& b) { return a.code != b.code ? a.code < b.code : a.index < b.index; });
  assign_huge(positions_, keyed.size());
  assign_huge(original_, keyed.size());
  assign_huge(codes_, keyed.size());
  for (std::size_t j = 0; j < keyed.size(); ++j) {
    positions_[j] = positions[keyed[j].index];
    original_[j] = keyed[j].index;
    codes_[j] = keyed[j].code;
  }

  // Level m: cells 2^m finest cells across; up to the level with a single cell per axis. No table
  // for m = 0 unless it is that level: no query starts there (search).
  for (int m = cells_per_axis_ > 1 ? 1 : 0;; ++m) {
    Level level;
    level.shift = 3 * m;
    std::size_t cells = 0;
    for (std::size_t j = 0; j < codes_.size(); ++j)
      if (j == 0 || (codes_[j] >> level.shift) != (codes_[j - 1] >> level.shift)) ++cells;
    std::size_t slots = 2;
    while (slots < 2 * cells) slots <<= 1;
    level.mask = slots - 1;
    assign_huge(level.keys, slots);
    assign_huge(level.begin, slots);
    assign_huge(level.end, slots);
    for (std::size_t j = 0; j < codes_.size();) {
      const std::uint64_t key = codes_[j] >> level.shift;
      std::size_t e = j + 1;
      while (e < codes_.size() && (codes_[e] >> level.shift) == key) ++e;
      std::uint64_t slot = hash_key(key) & level.mask;
      while (level.keys[slot] != 0) slot = (slot + 1) & level.mask;
      level.keys[slot] = key + 1;
      level.begin[slot] = static_cast<std::uint32_t>(j);
      level.end[slot] = static_cast<std::uint32_t>(e);
      j = e;
    }
    levels_.push_back(std::move(level));
    if ((cells_per_axis_ >> m) <= 1 || m >= kBits) break;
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

void NeighbourGrid::gather(const Level& level, int level_index, std::uint64_t cx, std::uint64_t cy, std::uint64_t cz,
                           int ring, Scratch& scratch) const {
  scratch.candidates.clear();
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
        for (std::uint32_t s = b; s < e; ++s) scratch.candidates.push_back(s);
      }
  (void)level_index;
  // By distance from the centre of the query's cell: a query at distance delta from it can stop
  // once a candidate lies farther than delta + its k-th distance (triangle inequality).
  const double size = cell_ * static_cast<double>(std::uint64_t{1} << (level.shift / 3));
  const Vec3d center = lo_ + Vec3d{(static_cast<double>(cx) + 0.5) * size, (static_cast<double>(cy) + 0.5) * size,
                                   (static_cast<double>(cz) + 0.5) * size};
  auto& ranked = scratch.ranked;
  ranked.clear();
  for (std::uint32_t s : scratch.candidates) {
    const float distance = static_cast<float>(length(to_double(positions_[s]) - center));
    ranked.push_back(std::uint64_t{std::bit_cast<std::uint32_t>(distance)} << 32 | s);
  }
  std::sort(ranked.begin(), ranked.end());
  scratch.from_center.resize(ranked.size());
  for (std::size_t m = 0; m < ranked.size(); ++m) {
    scratch.candidates[m] = static_cast<std::uint32_t>(ranked[m]);
    scratch.from_center[m] = std::bit_cast<float>(static_cast<std::uint32_t>(ranked[m] >> 32));
  }
  scratch.center = to_float(center);
}

std::size_t NeighbourGrid::nearest(std::size_t j, std::size_t k, std::uint32_t* indices, float* squared_distances,
                                   Scratch& scratch) const {
  if (k == 0 || positions_.empty()) return 0;
  return search(positions_[j], codes_[j], k, indices, squared_distances, scratch);
}

std::size_t NeighbourGrid::nearest_to(Vec3f q, std::size_t k, std::uint32_t* indices, float* squared_distances,
                                      Scratch& scratch) const {
  if (k == 0 || positions_.empty() || !is_finite(q)) return 0;
  auto coord = [&](double v, double origin) {
    const double c = std::clamp((v - origin) / cell_, 0.0, static_cast<double>(cells_per_axis_ - 1));
    return static_cast<std::uint64_t>(c);
  };
  const Vec3d p = to_double(q);
  return search(q, morton(coord(p.x, lo_.x), coord(p.y, lo_.y), coord(p.z, lo_.z)), k, indices, squared_distances,
                scratch);
}

std::size_t NeighbourGrid::search(Vec3f q, std::uint64_t code, std::size_t k, std::uint32_t* indices,
                                  float* squared_distances, Scratch& scratch) const {
  const std::uint64_t fx = compact_bits_by_3(code), fy = compact_bits_by_3(code >> 1), fz = compact_bits_by_3(code >> 2);
  const std::size_t want = std::min(k, positions_.size());
  const int top = static_cast<int>(levels_.size()) - 1;
  // levels_[0] has cells twice the finest across (m = 1): the cell's list is gathered once for 8
  // times as many queries as on the finest cells, and the cut by distance from the centre below
  // keeps a query's scan about as short. Measured (bench/normals_bench.cpp, 10^6 points on the
  // dragon, one thread): 4.2 s of CPU for unoriented normals from the finest cells, 1.8 s from
  // m = 1. The finest cells still set the order of the points (order()), so the answers, and
  // everything visited in that order, are what they were.
  for (int l = 0, ring = 1;;) {
    const Level& level = levels_[static_cast<std::size_t>(l)];
    const int m = level.shift / 3;
    const std::uint64_t cx = fx >> m, cy = fy >> m, cz = fz >> m;
    const std::uint64_t block = (code >> level.shift) * 64 + static_cast<std::uint64_t>(ring);
    if (scratch.block_level != l || scratch.block_key != block) {
      gather(level, l, cx, cy, cz, ring, scratch);
      scratch.block_level = l;
      scratch.block_key = block;
    }
    // The k best so far, ascending by (squared distance, original index), by insertion.
    std::size_t found = 0;
    // Candidates come by distance from the centre of the query's cell: once one lies farther
    // from it than delta (the query's own distance from it) + the k-th distance so far, none of
    // the rest can be nearer (triangle inequality). Distances from the centre are rounded to
    // float; the margins keep the cut exact.
    const float delta = static_cast<float>(length(to_double(q) - to_double(scratch.center))) * 1.0001f + 1e-30f;
    float reach = std::numeric_limits<float>::infinity();
    const std::size_t count = scratch.candidates.size();
    for (std::size_t c = 0; c < count; ++c) {
      if (scratch.from_center[c] > reach) break;
      const std::uint32_t s = scratch.candidates[c];
      const Vec3f p = positions_[s];
      const float dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
      const float d2 = (dx * dx + dy * dy) + dz * dz;
      const std::uint32_t id = original_[s];
      if (found == want) {
        const float last = squared_distances[want - 1];
        if (d2 > last || (d2 == last && id > indices[want - 1])) continue;
      } else {
        ++found;
      }
      std::size_t at = found - 1;
      while (at > 0 && (squared_distances[at - 1] > d2 || (squared_distances[at - 1] == d2 && indices[at - 1] > id))) {
        squared_distances[at] = squared_distances[at - 1];
        indices[at] = indices[at - 1];
        --at;
      }
      squared_distances[at] = d2;
      indices[at] = id;
      if (found == want) reach = delta + std::sqrt(squared_distances[want - 1]) * 1.0001f;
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

}  // namespace pointvis::detail
