// Sign propagation over the neighbour graph (normal_field.h): Kruskal's maximum spanning forest
// with a union-find that keeps each point's parity relative to its root.
#include <algorithm>
#include <bit>
#include <cmath>
#include <span>

#include "core/huge_array.h"
#include "core/huge_pages.h"
#include "core/radix_sort.h"
#include "normals/normal_field.h"
#include "core/parallel_for.h"

namespace pointvis::detail {
namespace {

// One entry per point: its parent, and in the same 8 bytes what only one kind of point needs, the
// size of a root's set or another point's parity relative to its parent, so that each step of a
// find is one load. Measured (the forest over the 3.5 M edges of `pointvis normals` on 10^6
// dragon points, temporary timers, 7 alternating runs): with parent, size and parity in three
// arrays 0.137-0.203 s, median 0.180; like this 0.082-0.124 s, median 0.113; the same file.
struct UnionFind {
  struct Node {
    std::uint32_t parent;
    std::uint32_t extra;  // a root: its set's size; another point: its parity to the parent
  };
  std::vector<Node> nodes;

  explicit UnionFind(std::size_t n) {
    assign_huge(nodes, n);
    for (std::size_t i = 0; i < n; ++i) nodes[i] = {static_cast<std::uint32_t>(i), 1u};
  }
  std::uint32_t size(std::uint32_t root) const { return nodes[root].extra; }
  // Root of x and x's parity relative to it; compresses the path.
  std::uint32_t find(std::uint32_t x, std::uint8_t& p) {
    std::uint32_t root = x;
    std::uint32_t parity = 0;
    while (nodes[root].parent != root) {
      parity ^= nodes[root].extra;
      root = nodes[root].parent;
    }
    p = static_cast<std::uint8_t>(parity);
    // Second walk: point every node on the path at the root with its parity to the root.
    std::uint32_t to_root = parity;
    while (nodes[x].parent != x) {
      const Node step = nodes[x];
      nodes[x] = {root, to_root};
      to_root ^= step.extra;
      x = step.parent;
    }
    return root;
  }
  // Hangs root `child` under root `parent` with parity `link` to it.
  void attach(std::uint32_t child, std::uint32_t parent, std::uint8_t link) {
    nodes[parent].extra += nodes[child].extra;
    nodes[child] = {parent, link};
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
  const EdgeLayout layout(n * kGraphDegree);
  HugeArray<std::uint64_t> unsorted;
  unsorted.resize_for_overwrite(n * kGraphDegree);
  std::vector<std::size_t> written((n + kBlock - 1) / kBlock, 0);
  parallel_ranges(written.size(), threads, 1, [&](std::size_t first, std::size_t last) {
    for (std::size_t block = first; block < last; ++block) {
      const std::size_t begin = block * kBlock, end = std::min(n, begin + kBlock);
      std::uint64_t* const out = unsorted.data() + begin * kGraphDegree;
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
        for (std::size_t k = 0; k < kGraphDegree; ++k) {
          const std::uint32_t j = graph[i * kGraphDegree + k];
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
          out[count++] = layout.edge(std::min(std::abs(cosine), 1.0f), cosine < 0, i * kGraphDegree + k);
        }
      }
      written[block] = count;
    }
  });
  // By weight, descending, ties in the order the points gave them. The unsorted edges are freed
  // after the sort's first pass, so that its second array takes their pages.
  std::vector<std::span<const std::uint64_t>> segments;
  for (std::size_t block = 0; block < written.size(); ++block)
    segments.emplace_back(unsorted.data() + block * kBlock * kGraphDegree, written[block]);
  const HugeArray<std::uint64_t> edges = stable_radix_sort<std::uint64_t>(
      segments, [&layout](std::uint64_t e) { return layout.key(e); }, layout.weight_bits, threads, &unsorted);
  UnionFind sets(n);
  // The ends of an edge lie anywhere: its far end's entry in the graph is fetched 16 edges ahead,
  // both ends' entries in the forest 8 ahead. Without, propagate_signs on the 10^6-point dragon
  // took 0.70-0.80 s once the far end came from the graph, against 0.30-0.41 s (warm runs of a
  // probe, alternating; 0.29-0.50 s before the 8-byte edges).
  constexpr std::size_t kAheadSlot = 16, kAheadSets = 8;
  for (std::size_t at = 0; at < edges.size(); ++at) {
    if (at + kAheadSlot < edges.size()) __builtin_prefetch(&graph[layout.slot(edges[at + kAheadSlot])]);
    if (at + kAheadSets < edges.size()) {
      const std::size_t ahead = layout.slot(edges[at + kAheadSets]);
      __builtin_prefetch(&sets.nodes[ahead / kGraphDegree]);
      __builtin_prefetch(&sets.nodes[graph[ahead]]);
    }
    const std::uint64_t e = edges[at];
    const std::size_t slot = layout.slot(e);
    std::uint8_t pa, pb;
    const std::uint32_t ra = sets.find(static_cast<std::uint32_t>(slot / kGraphDegree), pa), rb = sets.find(graph[slot], pb);
    if (ra == rb) continue;
    if (limits.max_piece > 0 && sets.size(ra) + sets.size(rb) > limits.max_piece) continue;
    // b must end up with the sign that makes n_a . n_b >= 0.
    const std::uint8_t relation = layout.apart(e);
    const auto link = static_cast<std::uint8_t>(pa ^ pb ^ relation);
    // Union by size: the smaller set hangs under the larger root.
    if (sets.size(ra) >= sets.size(rb)) {
      sets.attach(rb, ra, link);
    } else {
      sets.attach(ra, rb, link);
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
