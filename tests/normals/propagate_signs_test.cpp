// propagate_signs (normal_field.h) on graphs known by construction: the heaviest edges carry the
// signs, creases and the size cap cut pieces, the threads change nothing; and the 8-byte edge
// layout it sorts keeps the weights' order and names both ends, for any cloud size.
#include "normals/normal_field.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace pointvis {
namespace {

using detail::kGraphDegree;
using detail::kNoNeighbour;

Vec3f unit_at(double degrees) {
  const double a = degrees * 3.14159265358979323846 / 180;
  return {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0};
}

// A graph of kGraphDegree entries per point from lists of neighbours (kNoNeighbour for the rest).
std::vector<std::uint32_t> graph_of(const std::vector<std::vector<std::uint32_t>>& rows) {
  std::vector<std::uint32_t> graph(rows.size() * kGraphDegree, kNoNeighbour);
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t k = 0; k < rows[i].size(); ++k) graph[i * kGraphDegree + k] = rows[i][k];
  return graph;
}

// Whether points i and j end up agreeing (n_i . n_j >= 0 once each is flipped as told).
bool agree(const detail::PieceSigns& s, const std::vector<Vec3f>& normals, std::size_t i, std::size_t j) {
  const float sign = s.flip[i] == s.flip[j] ? 1.0f : -1.0f;
  return sign * dot(normals[i], normals[j]) >= 0;
}

// A triangle whose three normals turn by 50 and 60 degrees: the edge between the first and the
// last (110 degrees apart, weight cos 70 = 0.34) is the lightest, and the tree takes the other
// two, so each point agrees with the next. Taking the light edge would flip the last point.
TEST(PropagateSigns, TheHeaviestEdgesCarryTheSigns) {
  const std::vector<Vec3f> normals = {unit_at(0), unit_at(50), unit_at(110)};
  const std::vector<std::uint32_t> graph = graph_of({{1, 2}, {0, 2}, {0, 1}});
  const detail::PieceSigns s = detail::propagate_signs(normals, graph, {}, 1);
  EXPECT_EQ(s.count, 1u);
  EXPECT_TRUE(agree(s, normals, 0, 1));
  EXPECT_TRUE(agree(s, normals, 1, 2));
  EXPECT_FALSE(agree(s, normals, 0, 2));  // the cut edge: 110 degrees apart either way
}

// A chain whose normals alternate in sign comes out as one piece of agreeing normals.
TEST(PropagateSigns, AChainOfFlippedNormalsComesOutAgreeing) {
  constexpr std::size_t n = 50;
  std::vector<Vec3f> normals(n);
  std::vector<std::vector<std::uint32_t>> rows(n);
  for (std::size_t i = 0; i < n; ++i) {
    normals[i] = unit_at(static_cast<double>(i)) * (i % 2 == 0 ? 1.0f : -1.0f);
    if (i > 0) rows[i].push_back(static_cast<std::uint32_t>(i - 1));
    if (i + 1 < n) rows[i].push_back(static_cast<std::uint32_t>(i + 1));
  }
  const detail::PieceSigns s = detail::propagate_signs(normals, graph_of(rows), {}, 2);
  EXPECT_EQ(s.count, 1u);
  for (std::size_t i = 0; i + 1 < n; ++i) EXPECT_TRUE(agree(s, normals, i, i + 1)) << i;
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(s.piece[i], 0u);
}

// Two flat pieces meeting at a right angle: with creases cut at 45 degrees they stay two pieces;
// a zero normal joins nothing; a size cap of 3 splits a chain of 7 into pieces of at most 3.
TEST(PropagateSigns, CreasesZeroNormalsAndTheSizeCapCutPieces) {
  const std::vector<Vec3f> normals = {unit_at(0), unit_at(2), unit_at(90), unit_at(92), Vec3f{}};
  const std::vector<std::uint32_t> graph = graph_of({{1, 2, 4}, {0, 3}, {0, 3}, {1, 2}, {0}});
  detail::PropagationLimits creases;
  creases.min_abs_cos = static_cast<float>(std::cos(45 * 3.14159265358979323846 / 180));
  const detail::PieceSigns cut = detail::propagate_signs(normals, graph, creases, 1);
  EXPECT_EQ(cut.count, 3u);
  EXPECT_EQ(cut.piece[0], cut.piece[1]);
  EXPECT_EQ(cut.piece[2], cut.piece[3]);
  EXPECT_NE(cut.piece[0], cut.piece[2]);
  EXPECT_NE(cut.piece[4], cut.piece[0]);
  EXPECT_NE(cut.piece[4], cut.piece[2]);
  EXPECT_EQ(detail::propagate_signs(normals, graph, {}, 1).count, 2u);  // only the zero normal apart

  std::vector<std::vector<std::uint32_t>> rows(7);
  for (std::uint32_t i = 0; i + 1 < 7; ++i) {
    rows[i].push_back(i + 1);
    rows[i + 1].push_back(i);
  }
  detail::PropagationLimits capped;
  capped.max_piece = 3;
  const detail::PieceSigns s = detail::propagate_signs(std::vector<Vec3f>(7, unit_at(0)), graph_of(rows), capped, 1);
  std::vector<std::size_t> size(s.count, 0);
  for (std::uint32_t p : s.piece) ++size[p];
  for (std::size_t k : size) EXPECT_LE(k, 3u);
  EXPECT_GE(s.count, 3u);
}

// On a random sphere with random signs and its 6 nearest as the graph: the same pieces and flips
// on 1, 2 and 3 threads, every tree edge agreeing.
TEST(PropagateSigns, TheThreadsChangeNothing) {
  const PointCloud sphere = test::random_sphere({0, 0, 0}, 1, 20000, 7);
  const std::size_t n = sphere.positions.size();
  std::vector<Vec3f> normals = sphere.normals;
  for (std::size_t i = 0; i < n; ++i)
    if ((i * 2654435761u) % 7 < 3) normals[i] = normals[i] * -1.0f;
  NormalSettings settings;
  settings.orientation = NormalOrientation::none;
  detail::FieldRequest want;
  want.graph = true;
  const detail::NormalField field = detail::estimate_normal_field(sphere.positions, settings, {}, want);
  const detail::PieceSigns one = detail::propagate_signs(normals, field.graph, {}, 1);
  EXPECT_EQ(one.count, 1u);
  for (int threads : {2, 3}) {
    const detail::PieceSigns many = detail::propagate_signs(normals, field.graph, {}, threads);
    EXPECT_EQ(many.piece, one.piece) << threads;
    EXPECT_EQ(many.flip, one.flip) << threads;
  }
  // Flipped as told, every normal faces out, as the sphere's do (the piece may come out inward).
  const float way = one.flip[0] ? -1.0f : 1.0f;
  std::size_t outward = 0;
  for (std::size_t i = 0; i < n; ++i)
    outward += way * (one.flip[i] ? -1.0f : 1.0f) * dot(normals[i], sphere.normals[i]) > 0 ? 1 : 0;
  EXPECT_TRUE(outward == n || outward == 0) << outward << " of " << n;
}

// The edge's key falls as its weight rises, and it gives back its slot and sign relation: with
// 33 slot bits (up to 1.4 x 10^9 points) every weight bit is kept; past that the low ones go.
TEST(EdgeLayout, KeysFallWithTheWeightAndTheSlotAndRelationComeBack) {
  for (const std::size_t slots : {std::size_t{6}, std::size_t{6'000'000}, std::size_t{1} << 33, std::size_t{3} << 40}) {
    const detail::EdgeLayout layout(slots);
    EXPECT_EQ(layout.slot_bits + layout.weight_bits, 63);
    const std::size_t last = slots - 1;
    float previous_weight = 0;
    std::uint64_t previous_key = std::numeric_limits<std::uint64_t>::max();
    for (const float w : {0.0f, 1e-6f, 0.25f, 0.5f, 0.75f, 0.999f, 1.0f}) {
      for (const bool apart : {false, true})
        for (const std::size_t slot : {std::size_t{0}, last / 2, last}) {
          const std::uint64_t e = layout.edge(w, apart, slot);
          EXPECT_EQ(layout.slot(e), slot);
          EXPECT_EQ(layout.apart(e), apart ? 1 : 0);
          EXPECT_EQ(layout.key(e), layout.key(layout.edge(w, !apart, last - slot)));  // the key is the weight's
        }
      const std::uint64_t key = layout.key(layout.edge(w, false, 0));
      if (w - previous_weight > 1e-3f) {
        EXPECT_LT(key, previous_key) << w;
      } else {
        EXPECT_LE(key, previous_key) << w;
      }
      previous_key = key;
      previous_weight = w;
    }
    if (layout.weight_bits == 30) {  // every bit of a weight below 1 distinguishes it
      EXPECT_NE(layout.key(layout.edge(0.5f, false, 0)), layout.key(layout.edge(std::nextafter(0.5f, 1.0f), false, 0)));
    }
  }
  EXPECT_EQ(detail::EdgeLayout(6'000'000).weight_bits, 30);
  EXPECT_EQ(detail::EdgeLayout(std::size_t{3} << 40).weight_bits, 21);
}

}  // namespace
}  // namespace pointvis
