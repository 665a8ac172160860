// Sign propagation over the neighbour graph (normal_field.h): Kruskal's maximum spanning forest
// with a union-find that keeps each point's parity relative to its root.
#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <span>

#include "core/huge_array.h"
#include "core/huge_pages.h"
#include "core/radix_sort.h"
#include "normals/normal_field.h"
#include "core/parallel_for.h"

namespace pointvis::detail {
namespace {

struct Edge {
  // Bits 0-30: ~bits of the weight (a float in [0, 1], whose sign bit is 0, so its complement's
  // top bit is always 1 and the other 31 order as the weights, descending); bit 31: whether the
  // two normals point apart (their sign relation, so the forest need not fetch them again).
  std::uint32_t key;
  std::uint32_t a, b;
};
constexpr std::uint32_t kApart = 0x80000000u;

struct UnionFind {
  std::vector<std::uint32_t> parent, size;
  std::vector<std::uint8_t> parity;  // relative to the parent

  explicit UnionFind(std::size_t n) {
    assign_huge(parent, n);
    assign_huge(size, n, 1u);
    assign_huge(parity, n, std::uint8_t{0});
    std::iota(parent.begin(), parent.end(), 0u);
  }
  // Root of x and x's parity relative to it; compresses the path.
  std::uint32_t find(std::uint32_t x, std::uint8_t& p) {
    std::uint32_t root = x;
    p = 0;
    while (parent[root] != root) {
      p ^= parity[root];
      root = parent[root];
    }
    // Second walk: point every node on the path at the root with its parity to the root.
    std::uint8_t to_root = p;
    while (parent[x] != x) {
      const std::uint32_t next = parent[x];
      const std::uint8_t step = parity[x];
      parent[x] = root;
      parity[x] = to_root;
      to_root ^= step;
      x = next;
    }
    return root;
  }
};

}  // namespace

bool edge_allowed(const PropagationLimits& limits, std::span<const Vec3f> normals, std::uint32_t i, std::uint32_t j) {
  const Vec3f ni = normals[i], nj = normals[j];
  if (ni == Vec3f{} || nj == Vec3f{}) return false;
  if (std::abs(dot(ni, nj)) < limits.min_abs_cos) return false;
  if (limits.max_off_plane < 1 && limits.positions.size() == normals.size()) {
    const Vec3f d = limits.positions[j] - limits.positions[i];
    const float offset = std::max(std::abs(dot(d, ni)), std::abs(dot(d, nj)));
    if (offset > limits.max_off_plane * length(d)) {
      const float noise = limits.thickness.empty() ? 0.0f : 3 * (limits.thickness[i] + limits.thickness[j]);
      if (offset > noise) return false;
    }
  }
  return true;
}

PieceSigns propagate_signs(std::span<const Vec3f> normals, std::span<const std::uint32_t> graph,
                           const PropagationLimits& limits, int threads) {
  const std::size_t n = normals.size();
  // The neighbours' normals, positions and rows lie anywhere in memory (the graph is in input
  // order): fetched some points ahead, their cache misses overlap instead of stalling each edge.
  constexpr std::size_t kAhead = 8;
  const bool with_positions = limits.max_off_plane < 1 && limits.positions.size() == n;
  const auto row = [&](std::size_t i) { return graph.subspan(i * kGraphDegree, kGraphDegree); };
  // The edges of each block of points on the threads, each block into its own part of one
  // array (room for a whole row per point; the pages past what a block writes are never touched),
  // then sorted from the blocks in block order: the order the points give them, whatever the threads.
  constexpr std::size_t kBlock = 1 << 16;
  HugeArray<Edge> slots;
  slots.resize_for_overwrite(n * kGraphDegree);
  std::vector<std::size_t> written((n + kBlock - 1) / kBlock, 0);
  parallel_ranges(written.size(), threads, 1, [&](std::size_t first, std::size_t last) {
    for (std::size_t block = first; block < last; ++block) {
      const std::size_t begin = block * kBlock, end = std::min(n, begin + kBlock);
      Edge* const out = slots.data() + begin * kGraphDegree;
      std::size_t count = 0;
      for (std::size_t i = begin; i < end; ++i) {
        if (i + kAhead < end)
          for (const std::uint32_t j : row(i + kAhead)) {
            if (j == kNoNeighbour) continue;
            __builtin_prefetch(&normals[j]);
            __builtin_prefetch(&graph[j * kGraphDegree]);
            if (with_positions) __builtin_prefetch(&limits.positions[j]);
          }
        const Vec3f ni = normals[i];
        if (ni == Vec3f{}) continue;
        for (const std::uint32_t j : row(i)) {
          if (j == kNoNeighbour) continue;
          // Where j < i lists i too, its row made this edge already, earlier in the edge order;
          // the second copy, of the same weight and later among equals, could only find a and b
          // joined or still too large to join (pieces only grow), so leaving it out changes nothing.
          if (j < i) {
            const auto back = row(j);
            if (std::find(back.begin(), back.end(), static_cast<std::uint32_t>(i)) != back.end()) continue;
          }
          if (!edge_allowed(limits, normals, static_cast<std::uint32_t>(i), j)) continue;
          const float cosine = dot(ni, normals[j]);
          const std::uint32_t weight = ~std::bit_cast<std::uint32_t>(std::min(std::abs(cosine), 1.0f)) & ~kApart;
          out[count++] = {weight | (cosine < 0 ? kApart : 0u), static_cast<std::uint32_t>(i), j};
        }
      }
      written[block] = count;
    }
  });
  // By weight, descending (bits 0-30 of the key), ties in the order the points gave them.
  std::vector<std::span<const Edge>> segments;
  for (std::size_t block = 0; block < written.size(); ++block)
    segments.emplace_back(slots.data() + block * kBlock * kGraphDegree, written[block]);
  const HugeArray<Edge> edges = stable_radix_sort<Edge>(
      segments, [](const Edge& e) { return std::uint64_t{e.key & ~kApart}; }, 31, threads);
  slots.clear();
  UnionFind sets(n);
  for (const Edge& e : edges) {
    std::uint8_t pa, pb;
    const std::uint32_t ra = sets.find(e.a, pa), rb = sets.find(e.b, pb);
    if (ra == rb) continue;
    if (limits.max_piece > 0 && sets.size[ra] + sets.size[rb] > limits.max_piece) continue;
    // b must end up with the sign that makes n_a . n_b >= 0.
    const auto relation = static_cast<std::uint8_t>(e.key >> 31);
    const auto link = static_cast<std::uint8_t>(pa ^ pb ^ relation);
    // Union by size: the smaller set hangs under the larger root.
    if (sets.size[ra] >= sets.size[rb]) {
      sets.parent[rb] = ra;
      sets.parity[rb] = link;
      sets.size[ra] += sets.size[rb];
    } else {
      sets.parent[ra] = rb;
      sets.parity[ra] = link;
      sets.size[rb] += sets.size[ra];
    }
  }
  PieceSigns out;
  assign_huge(out.piece, n);
  assign_huge(out.flip, n);
  std::vector<std::uint32_t> id;
  assign_huge(id, n, kNoNeighbour);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t p;
    const std::uint32_t root = sets.find(static_cast<std::uint32_t>(i), p);
    if (id[root] == kNoNeighbour) id[root] = out.count++;
    out.piece[i] = id[root];
    out.flip[i] = p;
  }
  return out;
}

}  // namespace pointvis::detail
